// ms_deform_attn: fast kernel vs pure-ATen reference (values and gradients),
// hand-derived values, finite-difference gradients of both implementations.
#include <gtest/gtest.h>

#include <ostream>
#include <vector>

#include "grad_check.h"
#include "level_layout.h"
#include "ops/ms_deform_attn.h"
#include "test_paths.h"

namespace dtcl::ops {
namespace {

using test::grad_check;
using test::max_abs_diff;

/// Tolerance between fast and reference outputs / gradients (float).
constexpr double kFloatTol = 1e-5;

struct MsdaCase {
  const char* name;
  int64_t batch, queries, heads, head_dim, points;
  std::vector<std::pair<int64_t, int64_t>> levels;  ///< (H_l, W_l)
  double loc_lo, loc_hi;                            ///< sampling locations ~ U(lo, hi)
  bool zero_weights;
};

void PrintTo(const MsdaCase& c, std::ostream* os) {
  *os << c.name << "{B=" << c.batch << " Q=" << c.queries << " H=" << c.heads
      << " Dh=" << c.head_dim << " P=" << c.points << " L=" << c.levels.size() << " loc=["
      << c.loc_lo << "," << c.loc_hi << "]}";
}

struct MsdaInputs {
  at::Tensor value, shapes, starts, loc, weights;
};

MsdaInputs make_inputs(const MsdaCase& c, at::ScalarType dtype) {
  const test::LevelLayout layout = test::make_level_layout(c.levels);
  const int64_t s = layout.total;
  const int64_t L = layout.levels;
  const auto opt = at::TensorOptions().dtype(dtype);
  MsdaInputs in;
  in.value = at::randn({c.batch, s, c.heads, c.head_dim}, opt);
  in.shapes = layout.shapes;
  in.starts = layout.starts;
  in.loc = at::rand({c.batch, c.queries, c.heads, L, c.points, 2}, opt) * (c.loc_hi - c.loc_lo) +
           c.loc_lo;
  in.weights = c.zero_weights ? at::zeros({c.batch, c.queries, c.heads, L, c.points}, opt)
                              : at::rand({c.batch, c.queries, c.heads, L, c.points}, opt);
  return in;
}

class MsDeformAttnTest : public ::testing::TestWithParam<MsdaCase> {};

TEST_P(MsDeformAttnTest, FastMatchesReferenceValuesAndGradients) {
  const MsdaInputs in = make_inputs(GetParam(), at::kFloat);
  std::vector<at::Tensor> grads[2];
  at::Tensor outs[2];
  const KernelImpl impls[2] = {KernelImpl::kFast, KernelImpl::kReference};
  for (int i = 0; i < 2; ++i) {
    const at::Tensor v = in.value.clone().set_requires_grad(true);
    const at::Tensor l = in.loc.clone().set_requires_grad(true);
    const at::Tensor w = in.weights.clone().set_requires_grad(true);
    outs[i] = ms_deform_attn(v, in.shapes, in.starts, l, w, impls[i]);
    // A fixed non-uniform upstream gradient so every output element matters.
    const at::Tensor r = at::arange(outs[i].numel(), at::kFloat).view(outs[i].sizes()).sin();
    (outs[i] * r).sum().backward();
    grads[i] = {v.grad(), l.grad(), w.grad()};
  }
  const MsdaCase& c = GetParam();
  ASSERT_EQ(outs[0].sizes(), at::IntArrayRef({c.batch, c.queries, c.heads * c.head_dim}));
  EXPECT_LE(max_abs_diff(outs[0], outs[1]), kFloatTol);
  for (int g = 0; g < 3; ++g) {
    ASSERT_TRUE(grads[0][g].defined() && grads[1][g].defined()) << "gradient " << g;
    EXPECT_LE(max_abs_diff(grads[0][g], grads[1][g]), kFloatTol * 10) << "gradient " << g;
  }
}

TEST_P(MsDeformAttnTest, FiniteDifferenceGradientsBothImpls) {
  const MsdaCase& c = GetParam();
  if (c.batch * c.queries == 0) GTEST_SKIP() << "nothing to differentiate";
  const MsdaInputs in = make_inputs(c, at::kDouble);
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const auto res = grad_check(
        [&](const std::vector<at::Tensor>& x) {
          return ms_deform_attn(x[0], in.shapes, in.starts, x[1], x[2], impl);
        },
        {in.value, in.loc, in.weights});
    EXPECT_TRUE(res.ok) << impl << ": " << res.message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, MsDeformAttnTest,
    ::testing::Values(MsdaCase{"one_level", 1, 3, 2, 3, 2, {{4, 5}}, 0.0, 1.0, false},
                      MsdaCase{
                          "many_levels", 2, 2, 2, 2, 2, {{4, 3}, {2, 2}, {1, 3}}, 0.0, 1.0, false},
                      MsdaCase{"outside_map", 1, 4, 1, 2, 3, {{3, 4}}, -0.6, 1.6, false},
                      MsdaCase{"zero_weights", 1, 2, 2, 2, 2, {{3, 3}}, 0.0, 1.0, true},
                      MsdaCase{"no_queries", 1, 0, 2, 2, 2, {{3, 3}}, 0.0, 1.0, false},
                      MsdaCase{"empty_batch", 0, 3, 2, 2, 2, {{3, 3}}, 0.0, 1.0, false}),
    [](const ::testing::TestParamInfo<MsdaCase>& info) { return std::string(info.param.name); });

// Hand-derived: a 2x2 level with values 0..3 (one head, one channel), a
// point at the centre (loc 0.5, 0.5 -> pixel (0.5, 0.5)) averages the four
// pixels; a point at pixel centre (0, 1) (loc (0.25, 0.75)) reads value 2;
// a point at loc (-0.25, 0.25) -> pixel (-1, 0) lies outside (zero).
TEST(MsDeformAttn, HandDerivedValues) {
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor value = at::arange(4, at::kFloat).view({1, 4, 1, 1});
    const at::Tensor shapes = at::tensor({2, 2}, at::kLong).view({1, 2});
    const at::Tensor starts = at::zeros({1}, at::kLong);
    const at::Tensor loc =
        at::tensor({0.5f, 0.5f, 0.25f, 0.75f, -0.25f, 0.25f}).view({1, 1, 1, 1, 3, 2});
    const at::Tensor w = at::tensor({1.0f, 0.5f, 3.0f}).view({1, 1, 1, 1, 3});
    const at::Tensor out = ms_deform_attn(value, shapes, starts, loc, w, impl);
    // 1.0 * 1.5 + 0.5 * 2 + 3.0 * 0
    EXPECT_NEAR(out.item<float>(), 2.5f, 1e-6) << impl;
  }
}

TEST(MsDeformAttn, RejectsMismatchedShapes) {
  const at::Tensor value = at::zeros({1, 6, 2, 4});
  const at::Tensor shapes = at::tensor({2, 2}, at::kLong).view({1, 2});
  const at::Tensor starts = at::zeros({1}, at::kLong);
  const at::Tensor loc = at::zeros({1, 3, 2, 1, 4, 2});
  const at::Tensor w = at::zeros({1, 3, 2, 1, 4});
  DTCL_EXPECT_THROW_TYPE_CONTAINS(
      ms_deform_attn(value, shapes, starts, loc, w), c10::Error,
      "ms_deform_attn: expected value with S = sum H_l*W_l = 4 rows, got 6");
}

}  // namespace
}  // namespace dtcl::ops
