// soft_union: hand values, fast kernel = reference in value and gradient
// (also where factors are exactly zero, where the reference's prod backward
// takes its zero path), finite differences, the empty case and error texts.
#include "ops/soft_union.h"

#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "grad_check.h"
#include "test_paths.h"

namespace {

using dtcl::ops::KernelImpl;
using dtcl::ops::soft_union;

TEST(SoftUnion, HandDerivedValues) {
  // Cells: (0.5, 0.5) -> 0.75; (1, 0.3) -> 1; (0, 0) -> 0; (0.2, 0.4) -> 1 − 0.8·0.6 = 0.52.
  const at::Tensor occ =
      at::tensor({0.5, 1.0, 0.0, 0.2, 0.5, 0.3, 0.0, 0.4}, at::kDouble).view({2, 4});
  for (const auto impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor u = soft_union(occ, impl);
    ASSERT_EQ(u.sizes(), at::IntArrayRef({4}));
    EXPECT_DOUBLE_EQ(u[0].item<double>(), 0.75) << impl;
    EXPECT_DOUBLE_EQ(u[1].item<double>(), 1.0) << impl;
    EXPECT_DOUBLE_EQ(u[2].item<double>(), 0.0) << impl;
    EXPECT_NEAR(u[3].item<double>(), 0.52, 1e-15) << impl;
  }
}

TEST(SoftUnion, HandDerivedGradientWithAZeroFactor) {
  // u = 1 − (1 − a)(1 − b)(1 − c) with a = 1: ∂u/∂a = (1 − b)(1 − c) = 0.8 · 0.5,
  // ∂u/∂b = ∂u/∂c = 0 (the a factor is zero).
  for (const auto impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor occ =
        at::tensor({1.0, 0.2, 0.5}, at::kDouble).view({3, 1}).set_requires_grad(true);
    soft_union(occ, impl).sum().backward();
    const at::Tensor g = occ.grad().flatten();
    EXPECT_DOUBLE_EQ(g[0].item<double>(), 0.4) << impl;
    EXPECT_DOUBLE_EQ(g[1].item<double>(), 0.0) << impl;
    EXPECT_DOUBLE_EQ(g[2].item<double>(), 0.0) << impl;
  }
}

TEST(SoftUnion, FastEqualsReferenceInValueAndGradient) {
  torch::manual_seed(3);
  // 7 maps of 37 x 53 cells (not a multiple of the task grain), with exact
  // zeros and ones as a rasterised line's centre and background have.
  at::Tensor occ = at::rand({7, 37, 53});
  occ.masked_fill_(at::rand({7, 37, 53}) < 0.2, 0.0);
  occ.masked_fill_(at::rand({7, 37, 53}) < 0.05, 1.0);
  const at::Tensor g = at::randn({37, 53});
  at::Tensor grads[2];
  at::Tensor values[2];
  int k = 0;
  for (const auto impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor x = occ.clone().set_requires_grad(true);
    values[k] = soft_union(x, impl);
    (values[k] * g).sum().backward();
    grads[k++] = x.grad();
  }
  EXPECT_LT((values[0] - values[1]).abs().max().item<double>(), 1e-6);
  EXPECT_LT((grads[0] - grads[1]).abs().max().item<double>(), 1e-5);
  EXPECT_GT(grads[0].abs().sum().item<double>(), 1.0);  // not trivially zero
}

TEST(SoftUnion, FiniteDifferenceGradient) {
  torch::manual_seed(4);
  const at::Tensor occ = at::rand({4, 3, 5}, at::kDouble) * 0.9;
  const auto r = dtcl::test::grad_check(
      [](const std::vector<at::Tensor>& in) { return soft_union(in[0], KernelImpl::kFast); },
      {occ});
  EXPECT_TRUE(r.ok) << r.message;
}

TEST(SoftUnion, NoMapsGiveZerosOfTheTrailingShape) {
  const at::Tensor u = soft_union(at::zeros({0, 6, 4}));
  ASSERT_EQ(u.sizes(), at::IntArrayRef({6, 4}));
  EXPECT_EQ(u.abs().sum().item<double>(), 0.0);
}

TEST(SoftUnion, ErrorsNameTheOpAndTheExpectedForm) {
  DTCL_EXPECT_THROW_TYPE_CONTAINS(soft_union(at::zeros({})), c10::Error,
                                  "soft_union: expected occupancies [N, ...], got a scalar");
  DTCL_EXPECT_THROW_TYPE_CONTAINS(soft_union(at::zeros({2, 3}, at::kLong)), c10::Error,
                                  "soft_union: expected floating occupancies, got Long");
}

}  // namespace
