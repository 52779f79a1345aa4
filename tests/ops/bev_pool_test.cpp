// bev_pool: fast segment sum vs index_add reference, hand-derived layout,
// dropped points, finite-difference gradients of both implementations.
#include <gtest/gtest.h>

#include <ostream>

#include "grad_check.h"
#include "ops/bev_pool.h"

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
  ASSERT_EQ(outs[0].sizes(), at::IntArrayRef({c.grid.batch, c.channels, c.grid.nz, c.grid.nx,
                                              c.grid.ny}));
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

INSTANTIATE_TEST_SUITE_P(
    Shapes, BevPoolTest,
    ::testing::Values(BevPoolCase{"dense_duplicates", 40, 3, {1, 1, 2, 3}, 0},
                      BevPoolCase{"batch_and_height", 30, 2, {2, 2, 3, 2}, 0},
                      BevPoolCase{"points_outside", 30, 2, {1, 1, 3, 3}, 2},
                      BevPoolCase{"empty", 0, 4, {1, 1, 2, 2}, 0}),
    [](const ::testing::TestParamInfo<BevPoolCase>& info) { return std::string(info.param.name); });

// Two points in voxel (x=1, y=2, z=0, b=1), one in (0, 0, 0, 0), one outside.
TEST(BevPool, HandDerivedLayoutAndDroppedPoints) {
  const at::Tensor feats = at::tensor({1.0f, 10.0f, 2.0f, 20.0f, 4.0f, 40.0f, 8.0f, 80.0f})
                               .view({4, 2});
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
  try {
    bev_pool(at::zeros({3, 2}), at::zeros({3, 3}, at::kLong), BevPoolGrid{});
    FAIL() << "expected an error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bev_pool: expected coords [3, 4] (x, y, z, b), got [3, 3]"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dtcl::ops
