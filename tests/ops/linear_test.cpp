// ops::linear: a hand value, the oneDNN path = at::linear in value and in
// every gradient (2-D and batched inputs, with and without bias, strided
// input), the small-product fallback and the shape error.
#include "ops/linear.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "test_paths.h"

namespace {

using dtcl::ops::KernelImpl;
using dtcl::ops::linear;

TEST(Linear, HandDerivedValue) {
  // [1, 2] · [[3, 4], [5, 6]]ᵀ + [1, -1] = [1·3 + 2·4 + 1, 1·5 + 2·6 - 1] = [12, 16].
  const at::Tensor x = at::tensor({1.0f, 2.0f}).view({1, 2});
  const at::Tensor w = at::tensor({3.0f, 4.0f, 5.0f, 6.0f}).view({2, 2});
  const at::Tensor b = at::tensor({1.0f, -1.0f});
  for (const auto impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor y = linear(x, w, b, impl);
    EXPECT_FLOAT_EQ(y[0][0].item<float>(), 12.0f) << impl;
    EXPECT_FLOAT_EQ(y[0][1].item<float>(), 16.0f) << impl;
  }
}

struct Grads {
  at::Tensor y, gx, gw, gb;
};

Grads run(const at::Tensor& x0, const at::Tensor& w0, const at::Tensor& b0, KernelImpl impl) {
  const at::Tensor x = x0.detach().clone().set_requires_grad(true);
  const at::Tensor w = w0.detach().clone().set_requires_grad(true);
  const at::Tensor b = b0.defined() ? b0.detach().clone().set_requires_grad(true) : at::Tensor();
  const at::Tensor y = linear(x, w, b, impl);
  at::manual_seed(1);
  (y * at::randn(y.sizes())).sum().backward();
  return {y.detach(), x.grad(), w.grad(), b.defined() ? b.grad() : at::Tensor()};
}

void expect_close(const at::Tensor& a, const at::Tensor& r, const char* what) {
  ASSERT_EQ(a.sizes(), r.sizes()) << what;
  const double scale = std::max(1.0, r.abs().max().item<double>());
  EXPECT_LT((a - r).abs().max().item<double>(), 2e-6 * scale) << what;
}

TEST(Linear, FastPathEqualsReferenceInValueAndGradient) {
  at::manual_seed(0);
  const at::Tensor w = at::randn({96, 64}) * 0.1, b = at::randn({96});
  // 2-D rows, batched [B, Q, K], and a transposed (non-contiguous) input;
  // each product is above the fast-path threshold.
  const at::Tensor inputs[] = {at::randn({700, 64}), at::randn({2, 350, 64}),
                               at::randn({64, 700}).t()};
  for (const at::Tensor& x : inputs) {
    ASSERT_GE(x.numel() / 64 * 64 * 96, dtcl::ops::kLinearFastMinMacs);
    for (const at::Tensor& bias : {b, at::Tensor()}) {
      const Grads f = run(x, w, bias, KernelImpl::kFast);
      const Grads r = run(x, w, bias, KernelImpl::kReference);
      expect_close(f.y, r.y, "value");
      expect_close(f.gx, r.gx, "d/dx");
      expect_close(f.gw, r.gw, "d/dweight");
      if (bias.defined()) expect_close(f.gb, r.gb, "d/dbias");
    }
  }
}

TEST(Linear, SmallProductsAndOtherDtypesTakeTheReference) {
  at::manual_seed(2);
  const at::Tensor w = at::randn({8, 16}), b = at::randn({8});
  const at::Tensor x = at::randn({10, 16});
  EXPECT_TRUE(at::equal(linear(x, w, b), at::linear(x, w, b)));
  const at::Tensor xd = at::randn({4000, 16}, at::kDouble);
  EXPECT_TRUE(at::equal(linear(xd, w.to(at::kDouble), b.to(at::kDouble)),
                        at::linear(xd, w.to(at::kDouble), b.to(at::kDouble))));
}

TEST(Linear, FeatureMismatchIsAnError) {
  const at::Tensor w = at::randn({256, 256});
  EXPECT_THROW(linear(at::randn({4000, 128}), w, at::Tensor(), KernelImpl::kFast), c10::Error);
}

}  // namespace
