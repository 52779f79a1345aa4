// gkt_sample: fast kernel vs pure-ATen reference, hand-derived taps (border
// clamping, half-to-even rounding), finite-difference gradients of both.
#include <gtest/gtest.h>

#include <ostream>
#include <vector>

#include "grad_check.h"
#include "level_layout.h"
#include "ops/gkt_sample.h"
#include "test_paths.h"

namespace dtcl::ops {
namespace {

using test::grad_check;
using test::max_abs_diff;

constexpr double kFloatTol = 1e-5;

struct GktCase {
  const char* name;
  int64_t batch, queries, heads, head_dim;
  GktKernelSize kernel;
  std::vector<std::pair<int64_t, int64_t>> levels;
  double ref_lo, ref_hi;
  bool zero_weights;
};

void PrintTo(const GktCase& c, std::ostream* os) {
  *os << c.name << "{B=" << c.batch << " Q=" << c.queries << " H=" << c.heads
      << " Dh=" << c.head_dim << " kernel=" << c.kernel.height << "x" << c.kernel.width
      << " L=" << c.levels.size() << " ref=[" << c.ref_lo << "," << c.ref_hi << "]}";
}

struct GktInputs {
  at::Tensor value, shapes, starts, ref, weights;
};

GktInputs make_inputs(const GktCase& c, at::ScalarType dtype) {
  const test::LevelLayout layout = test::make_level_layout(c.levels);
  const int64_t s = layout.total;
  const int64_t L = layout.levels;
  const auto opt = at::TensorOptions().dtype(dtype);
  GktInputs in;
  in.value = at::randn({c.batch, s, c.heads, c.head_dim}, opt);
  in.shapes = layout.shapes;
  in.starts = layout.starts;
  in.ref = at::rand({c.batch, c.queries, c.heads, 2}, opt) * (c.ref_hi - c.ref_lo) + c.ref_lo;
  const std::vector<int64_t> wshape = {c.batch, c.queries, c.heads, L, c.kernel.taps()};
  in.weights = c.zero_weights ? at::zeros(wshape, opt) : at::rand(wshape, opt).softmax(-1);
  return in;
}

class GktSampleTest : public ::testing::TestWithParam<GktCase> {};

TEST_P(GktSampleTest, FastMatchesReferenceValuesAndGradients) {
  const GktCase& c = GetParam();
  const GktInputs in = make_inputs(c, at::kFloat);
  at::Tensor outs[2], gv[2], gw[2];
  const KernelImpl impls[2] = {KernelImpl::kFast, KernelImpl::kReference};
  for (int i = 0; i < 2; ++i) {
    const at::Tensor v = in.value.clone().set_requires_grad(true);
    const at::Tensor w = in.weights.clone().set_requires_grad(true);
    outs[i] = gkt_sample(v, in.shapes, in.starts, in.ref, w, c.kernel, impls[i]);
    const at::Tensor r = at::arange(outs[i].numel(), at::kFloat).view(outs[i].sizes()).cos();
    (outs[i] * r).sum().backward();
    gv[i] = v.grad();
    gw[i] = w.grad();
  }
  ASSERT_EQ(outs[0].sizes(), at::IntArrayRef({c.batch, c.queries, c.heads * c.head_dim}));
  EXPECT_LE(max_abs_diff(outs[0], outs[1]), kFloatTol);
  ASSERT_TRUE(gv[0].defined() && gv[1].defined() && gw[0].defined() && gw[1].defined());
  EXPECT_LE(max_abs_diff(gv[0], gv[1]), kFloatTol * 10);
  EXPECT_LE(max_abs_diff(gw[0], gw[1]), kFloatTol * 10);
}

TEST_P(GktSampleTest, FiniteDifferenceGradientsBothImpls) {
  const GktCase& c = GetParam();
  if (c.batch * c.queries == 0) GTEST_SKIP() << "nothing to differentiate";
  const GktInputs in = make_inputs(c, at::kDouble);
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const auto res = grad_check(
        [&](const std::vector<at::Tensor>& x) {
          return gkt_sample(x[0], in.shapes, in.starts, in.ref, x[1], c.kernel, impl);
        },
        {in.value, in.weights});
    EXPECT_TRUE(res.ok) << impl << ": " << res.message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, GktSampleTest,
    ::testing::Values(GktCase{"one_level_3x5", 1, 2, 2, 2, {3, 5}, {{3, 4}}, 0.0, 1.0, false},
                      GktCase{"many_levels", 2, 2, 1, 2, {3, 3}, {{3, 4}, {2, 3}}, 0.0, 1.0, false},
                      GktCase{"outside_clamped", 1, 3, 2, 2, {3, 5}, {{3, 4}}, -3.0, 4.0, false},
                      GktCase{"kernel_1x1", 1, 4, 1, 3, {1, 1}, {{3, 3}}, 0.0, 1.0, false},
                      GktCase{"zero_weights", 1, 2, 2, 2, {3, 5}, {{3, 3}}, 0.0, 1.0, true},
                      GktCase{"no_queries", 2, 0, 4, 2, {3, 5}, {{3, 3}}, 0.0, 1.0, false}),
    [](const ::testing::TestParamInfo<GktCase>& info) { return std::string(info.param.name); });

at::Tensor one_row_value() { return at::arange(4, at::kFloat).view({1, 4, 1, 1}); }

at::Tensor sample_row(float x, GktKernelSize k, KernelImpl impl) {
  const at::Tensor shapes = at::tensor({1, 4}, at::kLong).view({1, 2});
  const at::Tensor starts = at::zeros({1}, at::kLong);
  const at::Tensor ref = at::tensor({x, 0.5f}).view({1, 1, 1, 2});
  const at::Tensor w = at::ones({1, 1, 1, 1, k.taps()});
  return gkt_sample(one_row_value(), shapes, starts, ref, w, k, impl);
}

// A 1x4 map holding 0, 1, 2, 3 along the columns.
TEST(GktSample, HandDerivedTapsClampAndRoundHalfToEven) {
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    // x = 0: centre column 0, taps -2..2 clamp to 0, 0, 0, 1, 2 -> sum 3.
    EXPECT_FLOAT_EQ(sample_row(0.0f, {1, 5}, impl).item<float>(), 3.0f) << impl;
    // x·W = 2.5 rounds to 2 (half to even), 3.5 rounds to 4 and clamps to 3.
    EXPECT_FLOAT_EQ(sample_row(0.625f, {1, 1}, impl).item<float>(), 2.0f) << impl;
    EXPECT_FLOAT_EQ(sample_row(0.875f, {1, 1}, impl).item<float>(), 3.0f) << impl;
    // 3 rows on a 1-row map all clamp to row 0: 3 x (col 1 + col 2 + col 3).
    EXPECT_FLOAT_EQ(sample_row(0.5f, {3, 3}, impl).item<float>(), 18.0f) << impl;
    // Far outside stays at the border.
    EXPECT_FLOAT_EQ(sample_row(1e20f, {1, 1}, impl).item<float>(), 3.0f) << impl;
  }
}

TEST(GktSample, RejectsEvenKernel) {
  const at::Tensor shapes = at::tensor({1, 4}, at::kLong).view({1, 2});
  DTCL_EXPECT_THROW_TYPE_CONTAINS(
      gkt_sample(one_row_value(), shapes, at::zeros({1}, at::kLong), at::zeros({1, 1, 1, 2}),
                 at::zeros({1, 1, 1, 1, 4}), GktKernelSize{2, 2}),
      c10::Error, "gkt_sample: expected an odd positive kernel size, got (2, 2)");
}

}  // namespace
}  // namespace dtcl::ops
