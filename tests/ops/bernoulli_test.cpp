// bernoulli_fill and dropout: bit for bit the draws of libtorch's bernoulli_
// and at::dropout from the same seed, at sizes around the mt19937 state size
// and the block size, from a generator already part-way through its state,
// with the generator left where libtorch leaves it; dropout's gradient.
#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <torch/autograd.h>

#include <vector>

#include "ops/bernoulli.h"

namespace dtcl::ops {
namespace {

bool same(const at::Tensor& a, const at::Tensor& b) {
  return a.sizes() == b.sizes() && at::equal(a, b);
}

/// Draws `before` words' worth of other randomness, then fills a tensor of
/// `n` elements by `fill`, then draws 5 uniforms: the tensor and the
/// uniforms (the generator's state after the fill).
template <typename Fill>
std::pair<at::Tensor, at::Tensor> run(int64_t before, int64_t n, at::ScalarType dtype, Fill fill) {
  at::manual_seed(11);
  if (before > 0) at::rand({before});
  at::Tensor t = at::empty({n}, at::TensorOptions().dtype(dtype));
  fill(t);
  return {t, at::rand({5}, at::kDouble)};
}

TEST(BernoulliFill, SameDrawsAndGeneratorStateAsBernoulli) {
  const int64_t sizes[] = {1, 311, 312, 313, 623, 624, 625, 8192, 8193, 20000, 100003};
  for (const at::ScalarType dtype : {at::kFloat, at::kBool}) {
    for (const double p : {0.9, 0.5, 0.1}) {
      for (const int64_t before : {0, 1, 300, 700}) {
        for (const int64_t n : sizes) {
          SCOPED_TRACE(testing::Message()
                       << dtype << " p " << p << " before " << before << " n " << n);
          const auto want = run(before, n, dtype, [&](at::Tensor& t) { t.bernoulli_(p); });
          const auto got = run(before, n, dtype,
                               [&](at::Tensor& t) { bernoulli_fill(t, p, KernelImpl::kFast); });
          ASSERT_TRUE(same(got.first, want.first));
          ASSERT_TRUE(same(got.second, want.second));
        }
      }
    }
  }
}

TEST(BernoulliFill, ProbabilitiesZeroAndOneAndTheRate) {
  at::Tensor t = at::empty({50000});
  bernoulli_fill(t, 0.0, KernelImpl::kFast);
  EXPECT_EQ(t.sum().item<double>(), 0.0);
  bernoulli_fill(t, 1.0, KernelImpl::kFast);
  EXPECT_EQ(t.sum().item<double>(), 50000.0);
  bernoulli_fill(t, 0.3, KernelImpl::kFast);
  EXPECT_NEAR(t.mean().item<double>(), 0.3, 0.01);  // 5 sigma of a binomial mean: 0.0103
  EXPECT_THROW(bernoulli_fill(t, 1.5), c10::Error);
}

TEST(ApplyDropout, SameOutputAndGradientAsAtDropout) {
  for (const double p : {0.1, 0.5}) {
    at::manual_seed(3);
    const at::Tensor x0 = at::randn({7, 333});
    const at::Tensor g = at::randn({7, 333});
    at::Tensor y[2], dx[2];
    for (int k = 0; k < 2; ++k) {
      at::Tensor x = x0.clone().requires_grad_(true);
      at::manual_seed(5);
      y[k] = k == 0 ? at::dropout(x, p, true) : apply_dropout(x, p, true, KernelImpl::kFast);
      y[k].backward(g);
      dx[k] = x.grad();
    }
    EXPECT_TRUE(same(y[1], y[0])) << "p " << p;
    EXPECT_TRUE(same(dx[1], dx[0])) << "p " << p;
    // The kept elements are scaled by 1 / (1 - p), the rest are zero.
    const at::Tensor kept = y[1].ne(0);
    EXPECT_TRUE(at::allclose(y[1].masked_select(kept), x0.masked_select(kept) / (1 - p)));
  }
}

TEST(ApplyDropout, EvalAndZeroProbabilityAreTheIdentityOtherLayoutsFallBack) {
  const at::Tensor x = at::randn({4, 6});
  EXPECT_TRUE(apply_dropout(x, 0.5, false).is_same(x));
  EXPECT_TRUE(apply_dropout(x, 0.0, true).is_same(x));
  const at::Tensor xt = at::randn({6, 4}).t();  // not contiguous: libtorch's own dropout
  at::manual_seed(2);
  const at::Tensor want = at::dropout(xt, 0.3, true);
  at::manual_seed(2);
  EXPECT_TRUE(same(apply_dropout(xt, 0.3, true), want));
}

}  // namespace
}  // namespace dtcl::ops
