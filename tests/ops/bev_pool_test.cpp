// bev_pool and bev_pool_depth: fast tiled voxel sums vs the index_add
// reference (and the outer product for bev_pool_depth), hand-derived layouts,
// dropped points, finite-difference gradients of both implementations.
#include <gtest/gtest.h>

#include <ostream>

#include "grad_check.h"
#include "ops/bev_pool.h"
#include "test_paths.h"

namespace dtcl::ops {
namespace {

using test::grad_check;
using test::max_abs_diff;

constexpr double kFloatTol = 1e-5;

struct BevPoolCase {
  const char* name;
  int64_t points, channels;
  BevPoolGrid grid;
  int64_t outside_margin;  ///< coords drawn from [−margin, size + margin)
};

void PrintTo(const BevPoolCase& c, std::ostream* os) {
  *os << c.name << "{N=" << c.points << " C=" << c.channels << " B=" << c.grid.batch
      << " Z=" << c.grid.nz << " X=" << c.grid.nx << " Y=" << c.grid.ny
      << " margin=" << c.outside_margin << "}";
}

at::Tensor random_coords(const BevPoolCase& c) {
  const int64_t sizes[4] = {c.grid.nx, c.grid.ny, c.grid.nz, c.grid.batch};
  std::vector<at::Tensor> cols;
  for (int64_t s : sizes) {
    cols.push_back(at::randint(-c.outside_margin, s + c.outside_margin, {c.points}, at::kLong));
  }
  return at::stack(cols, 1);
}

class BevPoolTest : public ::testing::TestWithParam<BevPoolCase> {};

TEST_P(BevPoolTest, FastMatchesReferenceValuesAndGradients) {
  const BevPoolCase& c = GetParam();
  const at::Tensor feats = at::randn({c.points, c.channels});
  const at::Tensor coords = random_coords(c);
  at::Tensor outs[2], grads[2];
  const KernelImpl impls[2] = {KernelImpl::kFast, KernelImpl::kReference};
  for (int i = 0; i < 2; ++i) {
    const at::Tensor f = feats.clone().set_requires_grad(true);
    outs[i] = bev_pool(f, coords, c.grid, impls[i]);
    const at::Tensor r = at::arange(outs[i].numel(), at::kFloat).view(outs[i].sizes()).sin();
    (outs[i] * r).sum().backward();
    grads[i] = f.grad();
  }
  ASSERT_EQ(outs[0].sizes(),
            at::IntArrayRef({c.grid.batch, c.channels, c.grid.nz, c.grid.nx, c.grid.ny}));
  EXPECT_LE(max_abs_diff(outs[0], outs[1]), kFloatTol);
  ASSERT_TRUE(grads[0].defined() && grads[1].defined());
  EXPECT_LE(max_abs_diff(grads[0], grads[1]), kFloatTol);
}

TEST_P(BevPoolTest, FiniteDifferenceGradientsBothImpls) {
  const BevPoolCase& c = GetParam();
  if (c.points == 0) GTEST_SKIP() << "nothing to differentiate";
  const at::Tensor feats = at::randn({c.points, c.channels}, at::kDouble);
  const at::Tensor coords = random_coords(c);
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const auto res = grad_check(
        [&](const std::vector<at::Tensor>& x) { return bev_pool(x[0], coords, c.grid, impl); },
        {feats});
    EXPECT_TRUE(res.ok) << impl << ": " << res.message;
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, BevPoolTest,
                         ::testing::Values(BevPoolCase{"dense_duplicates", 40, 3, {1, 1, 2, 3}, 0},
                                           BevPoolCase{"batch_and_height", 30, 2, {2, 2, 3, 2}, 0},
                                           BevPoolCase{"points_outside", 30, 2, {1, 1, 3, 3}, 2},
                                           BevPoolCase{"empty", 0, 4, {1, 1, 2, 2}, 0}),
                         [](const ::testing::TestParamInfo<BevPoolCase>& info) {
                           return std::string(info.param.name);
                         });

// Two points in voxel (x=1, y=2, z=0, b=1), one in (0, 0, 0, 0), one outside.
TEST(BevPool, HandDerivedLayoutAndDroppedPoints) {
  const at::Tensor feats =
      at::tensor({1.0f, 10.0f, 2.0f, 20.0f, 4.0f, 40.0f, 8.0f, 80.0f}).view({4, 2});
  const at::Tensor coords =
      at::tensor({1, 2, 0, 1, 1, 2, 0, 1, 0, 0, 0, 0, 2, 0, 0, 0}, at::kLong).view({4, 4});
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor out = bev_pool(feats, coords, BevPoolGrid{2, 1, 2, 3}, impl);
    ASSERT_EQ(out.sizes(), at::IntArrayRef({2, 2, 1, 2, 3})) << impl;
    EXPECT_FLOAT_EQ(out[1][0][0][1][2].item<float>(), 3.0f) << impl;
    EXPECT_FLOAT_EQ(out[1][1][0][1][2].item<float>(), 30.0f) << impl;
    EXPECT_FLOAT_EQ(out[0][0][0][0][0].item<float>(), 4.0f) << impl;
    EXPECT_FLOAT_EQ(out[0][1][0][0][0].item<float>(), 40.0f) << impl;
    // Everything else, including where the x = 2 point would land, is zero.
    EXPECT_FLOAT_EQ(out.sum().item<float>(), 77.0f) << impl;
  }
}

TEST(BevPool, RejectsBadCoords) {
  DTCL_EXPECT_THROW_TYPE_CONTAINS(
      bev_pool(at::zeros({3, 2}), at::zeros({3, 3}, at::kLong), BevPoolGrid{}), c10::Error,
      "bev_pool: expected coords [3, 4] (x, y, z, b), got [3, 3]");
}

// ---- bev_pool_depth: the depth × context (BEVPoolv2) form ----

struct BevPoolDepthCase {
  const char* name;
  int64_t cams, bins, h, w, channels;  ///< M, D, h, w, C
  BevPoolGrid grid;
  int64_t outside_margin;
};

void PrintTo(const BevPoolDepthCase& c, std::ostream* os) {
  *os << c.name << "{M=" << c.cams << " D=" << c.bins << " h=" << c.h << " w=" << c.w
      << " C=" << c.channels << " B=" << c.grid.batch << " Z=" << c.grid.nz << " X=" << c.grid.nx
      << " Y=" << c.grid.ny << " margin=" << c.outside_margin << "}";
}

struct DepthInputs {
  at::Tensor depth, context, coords;
};

DepthInputs random_depth_inputs(const BevPoolDepthCase& c, at::ScalarType dtype) {
  DepthInputs in;
  in.depth = at::rand({c.cams, c.bins, c.h, c.w}, dtype);
  in.context = at::randn({c.cams, c.channels, c.h, c.w}, dtype);
  in.coords = random_coords(
      BevPoolCase{c.name, c.cams * c.bins * c.h * c.w, c.channels, c.grid, c.outside_margin});
  return in;
}

class BevPoolDepthTest : public ::testing::TestWithParam<BevPoolDepthCase> {};

TEST_P(BevPoolDepthTest, FastMatchesReferenceValuesAndGradients) {
  const BevPoolDepthCase& c = GetParam();
  const DepthInputs in = random_depth_inputs(c, at::kFloat);
  at::Tensor outs[2], grad_depth[2], grad_context[2];
  const KernelImpl impls[2] = {KernelImpl::kFast, KernelImpl::kReference};
  for (int i = 0; i < 2; ++i) {
    const at::Tensor d = in.depth.clone().set_requires_grad(true);
    const at::Tensor x = in.context.clone().set_requires_grad(true);
    outs[i] = bev_pool_depth(d, x, in.coords, c.grid, impls[i]);
    const at::Tensor r = at::arange(outs[i].numel(), at::kFloat).view(outs[i].sizes()).sin();
    (outs[i] * r).sum().backward();
    grad_depth[i] = d.grad();
    grad_context[i] = x.grad();
  }
  ASSERT_EQ(outs[0].sizes(),
            at::IntArrayRef({c.grid.batch, c.channels, c.grid.nz, c.grid.nx, c.grid.ny}));
  EXPECT_LE(max_abs_diff(outs[0], outs[1]), kFloatTol);
  ASSERT_TRUE(grad_depth[0].defined() && grad_depth[1].defined());
  ASSERT_TRUE(grad_context[0].defined() && grad_context[1].defined());
  EXPECT_LE(max_abs_diff(grad_depth[0], grad_depth[1]), kFloatTol);
  EXPECT_LE(max_abs_diff(grad_context[0], grad_context[1]), kFloatTol);
  // The fused form equals bev_pool of the explicitly lifted features.
  const at::Tensor lifted = (in.depth.unsqueeze(-1) * in.context.permute({0, 2, 3, 1}).unsqueeze(1))
                                .reshape({-1, c.channels});
  EXPECT_LE(max_abs_diff(outs[0], bev_pool(lifted, in.coords, c.grid, KernelImpl::kFast)),
            kFloatTol);
}

TEST_P(BevPoolDepthTest, FiniteDifferenceGradientsBothImpls) {
  const BevPoolDepthCase& c = GetParam();
  if (c.bins == 0) GTEST_SKIP() << "nothing to differentiate";
  const DepthInputs in = random_depth_inputs(c, at::kDouble);
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const auto res = grad_check(
        [&](const std::vector<at::Tensor>& x) {
          return bev_pool_depth(x[0], x[1], in.coords, c.grid, impl);
        },
        {in.depth, in.context});
    EXPECT_TRUE(res.ok) << impl << ": " << res.message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, BevPoolDepthTest,
    ::testing::Values(BevPoolDepthCase{"one_camera_duplicates", 1, 3, 2, 3, 4, {1, 1, 2, 3}, 0},
                      BevPoolDepthCase{"batch_and_height", 4, 2, 2, 2, 3, {2, 2, 3, 2}, 0},
                      BevPoolDepthCase{"points_outside", 2, 3, 2, 2, 2, {1, 1, 3, 3}, 2},
                      BevPoolDepthCase{"no_bins", 2, 0, 2, 2, 3, {1, 1, 2, 2}, 0}),
    [](const ::testing::TestParamInfo<BevPoolDepthCase>& info) {
      return std::string(info.param.name);
    });

// One camera, 2 bins, 1 x 2 pixels, 2 channels: context (1, 10) at pixel 0 and
// (2, 20) at pixel 1. Points (d, j): (0, 0) and (1, 1) share voxel (1, 0),
// (0, 1) goes to (0, 1), (1, 0) falls outside.
TEST(BevPoolDepth, HandDerivedSums) {
  const at::Tensor depth = at::tensor({0.5f, 0.25f, 0.75f, 0.125f}).view({1, 2, 1, 2});
  const at::Tensor context = at::tensor({1.0f, 2.0f, 10.0f, 20.0f}).view({1, 2, 1, 2});
  const at::Tensor coords =
      at::tensor({1, 0, 0, 0, 0, 1, 0, 0, 5, 0, 0, 0, 1, 0, 0, 0}, at::kLong).view({4, 4});
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor out = bev_pool_depth(depth, context, coords, BevPoolGrid{1, 1, 2, 2}, impl);
    ASSERT_EQ(out.sizes(), at::IntArrayRef({1, 2, 1, 2, 2})) << impl;
    // Voxel (1, 0): 0.5·(1, 10) + 0.125·(2, 20) = (0.75, 7.5).
    EXPECT_FLOAT_EQ(out[0][0][0][1][0].item<float>(), 0.75f) << impl;
    EXPECT_FLOAT_EQ(out[0][1][0][1][0].item<float>(), 7.5f) << impl;
    // Voxel (0, 1): 0.25·(2, 20).
    EXPECT_FLOAT_EQ(out[0][0][0][0][1].item<float>(), 0.5f) << impl;
    EXPECT_FLOAT_EQ(out[0][1][0][0][1].item<float>(), 5.0f) << impl;
    EXPECT_FLOAT_EQ(out.sum().item<float>(), 13.75f) << impl;
  }
}

TEST(BevPoolDepth, RejectsMismatchedContext) {
  DTCL_EXPECT_THROW_TYPE_CONTAINS(
      bev_pool_depth(at::zeros({2, 3, 4, 5}), at::zeros({2, 8, 4, 6}),
                     at::zeros({120, 4}, at::kLong), BevPoolGrid{}),
      c10::Error, "bev_pool_depth: expected context [2, C, 4, 5], got [2, 8, 4, 6]");
  DTCL_EXPECT_THROW_TYPE_CONTAINS(
      bev_pool_depth(at::zeros({2, 3, 4, 5}), at::zeros({2, 8, 4, 5}),
                     at::zeros({119, 4}, at::kLong), BevPoolGrid{}),
      c10::Error, "bev_pool_depth: expected coords [120, 4] (x, y, z, b), got [119, 4]");
}

}  // namespace
}  // namespace dtcl::ops
