#include <gtest/gtest.h>

#include <cmath>

#include "losses/mcl_loss.h"

namespace dtcl::losses {
namespace {

// 4 × 4 cells of 1 m over [−2, 2]²: centres at ±0.5, ±1.5.
const OccupancyGrid kGrid{-2, -2, 1.0, 4, 4};
const Range2d kRange{-2, -2, 2, 2};

at::Tensor se2(double theta, double tx, double ty) {
  const double c = std::cos(theta), s = std::sin(theta);
  return at::tensor({c, -s, tx, s, c, ty, 0.0, 0.0, 1.0}).to(at::kFloat).reshape({1, 3, 3});
}

TEST(SoftRaster, HandComputedDistances) {
  // Horizontal line y = 0.5 across the canvas; σ = 1.
  const auto line = at::tensor({-2.f, 0.5f, 2.f, 0.5f}).reshape({1, 2, 2});
  const auto g = soft_polyline_raster(line, kGrid, 1.0);
  ASSERT_EQ(g.sizes(), (at::IntArrayRef{4, 4}));
  EXPECT_NEAR(g[2][0].item<double>(), 1.0, 1e-6);             // row 2 ↔ y = 0.5
  EXPECT_NEAR(g[1][3].item<double>(), std::exp(-0.5), 1e-6);  // d = 1
  EXPECT_NEAR(g[0][1].item<double>(), std::exp(-2.0), 1e-6);  // d = 2
  // Beyond the end point the distance is to the end point: segment x ≤ 0.
  const auto half = at::tensor({-2.f, 0.5f, 0.f, 0.5f}).reshape({1, 2, 2});
  EXPECT_NEAR(soft_polyline_raster(half, kGrid, 1.0)[2][3].item<double>(), std::exp(-1.5 * 1.5 / 2),
              1e-6);
  // Two lines combine as 1 − (1 − o1)(1 − o2); none gives zeros.
  const auto two = at::cat({line, line});
  EXPECT_NEAR(soft_polyline_raster(two, kGrid, 1.0)[1][3].item<double>(),
              1 - std::pow(1 - std::exp(-0.5), 2), 1e-6);
  EXPECT_DOUBLE_EQ(soft_polyline_raster(at::zeros({0, 2, 2}), kGrid, 1.0).sum().item<double>(),
                   0.0);
}

TEST(Warp, IdentityTranslationAndRotation) {
  const auto h = at::arange(16, at::kFloat).reshape({1, 1, 4, 4});
  const auto id = warp_to_current(h, se2(0, 0, 0), kGrid);
  EXPECT_TRUE(at::allclose(id.grid, h, 1e-5, 1e-5));
  EXPECT_DOUBLE_EQ(id.valid.sum().item<double>(), 16.0);
  // History → current moves points +1 m in x: current column j shows
  // history column j − 1; column 0's source is off the history canvas.
  const auto tr = warp_to_current(h, se2(0, 1, 0), kGrid);
  EXPECT_TRUE(at::allclose(tr.grid.slice(3, 1), h.slice(3, 0, 3), 1e-5, 1e-5));
  EXPECT_DOUBLE_EQ(tr.valid.select(3, 0).sum().item<double>(), 0.0);
  EXPECT_DOUBLE_EQ(tr.valid.sum().item<double>(), 12.0);
  // +90° about the origin: current (x, y) comes from history (y, −x).
  const auto rot = warp_to_current(h, se2(M_PI / 2, 0, 0), kGrid);
  // Current cell row 3, col 0 = (−1.5, 1.5) ← history (1.5, 1.5) = row 3, col 3.
  EXPECT_NEAR(rot.grid[0][0][3][0].item<double>(), h[0][0][3][3].item<double>(), 1e-4);
  EXPECT_DOUBLE_EQ(rot.valid.sum().item<double>(), 16.0);
}

TEST(Discrepancy, L1DiceIouByHand) {
  const auto a = at::ones({1, 1, 2, 2});
  const auto b = at::zeros({1, 1, 2, 2});
  auto valid = at::zeros({1, 1, 2, 2});
  valid[0][0][0] = 1;  // two valid cells
  EXPECT_DOUBLE_EQ(occupancy_discrepancy(a, b, valid, MclVariant::kL1).item<double>(), 1.0);
  // Dice: 1 − (0 + 1) / (2 + 1); IoU: 1 − 1 / (2 + 1).
  EXPECT_NEAR(occupancy_discrepancy(a, b, valid, MclVariant::kDice).item<double>(), 2.0 / 3, 1e-6);
  EXPECT_NEAR(occupancy_discrepancy(a, b, valid, MclVariant::kIou).item<double>(), 2.0 / 3, 1e-6);
  EXPECT_DOUBLE_EQ(occupancy_discrepancy(a, a, valid, MclVariant::kDice).item<double>(), 0.0);
  EXPECT_DOUBLE_EQ(
      occupancy_discrepancy(a, b, at::zeros_like(valid), MclVariant::kL1).item<double>(), 0.0);
}

TEST(ClassOccupancy, ThresholdSelectsInstancesPerClass) {
  const auto pts = normalize_points(
      at::tensor({-2.f, 0.5f, 2.f, 0.5f, -2.f, -1.5f, 2.f, -1.5f}).reshape({1, 2, 2, 2}), kRange);
  // Query 0: class 1 (p ≈ 0.88); query 1: class probabilities ≈ 0.27 (dropped).
  const auto logits = at::tensor({-5.f, 2.f, -1.f, -1.f}).reshape({1, 2, 2});
  const auto occ = class_occupancy(logits, pts, kRange, kGrid, OccupancyOptions{0.4, 0.5});
  ASSERT_EQ(occ.sizes(), (at::IntArrayRef{1, 2, 4, 4}));
  EXPECT_DOUBLE_EQ(occ[0][0].sum().item<double>(), 0.0);
  EXPECT_NEAR(occ[0][1][2].sum().item<double>(), 4.0, 1e-5);
  EXPECT_LT(occ[0][1][0].sum().item<double>(), 2e-3);  // query 1's row stays empty
}

TEST(Mcl, GradientMovesAMisplacedLineTowardTheWarpedHistory) {
  // 8 × 8 cells of 0.5 m over [−2, 2]². History line at y = −0.5 in its own
  // frame; the ego moved so history → current adds +1 m in y: y = 0.5 now.
  const OccupancyGrid grid{-2, -2, 0.5, 8, 8};
  const auto logits = at::full({1, 1, 1}, 5.0);
  const auto h_pts =
      normalize_points(at::tensor({-2.f, -0.5f, 2.f, -0.5f}).reshape({1, 1, 2, 2}), kRange);
  const OccupancyOptions oo{0.4, 0.5};
  const auto warped =
      warp_to_current(class_occupancy(logits, h_pts, kRange, grid, oo), se2(0, 0, 1.0), grid);
  // The current prediction starts 1 m too far forward, at y = 1.5.
  auto pts = normalize_points(at::tensor({-2.f, 1.5f, 2.f, 1.5f}).reshape({1, 1, 2, 2}), kRange)
                 .requires_grad_();
  auto loss_of = [&]() {
    const auto cur = class_occupancy(logits, pts, kRange, grid, oo);
    return occupancy_discrepancy(warped.grid, cur, warped.valid, MclVariant::kL1);
  };
  const double first = loss_of().item<double>();
  for (int step = 0; step < 40; ++step) {
    const auto l = loss_of();
    l.backward();
    ASSERT_TRUE(pts.grad().defined());
    if (step == 0) {
      // The y-gradient of both end points points up (descent moves them down).
      EXPECT_GT(pts.grad()[0][0].select(1, 1).min().item<double>(), 0.0);
    }
    const at::NoGradGuard g;
    pts.sub_(pts.grad() * 0.05);
    pts.grad().zero_();
  }
  const double last = loss_of().item<double>();
  EXPECT_LT(last, 0.5 * first);
  const auto y = denormalize_points(pts.detach(), kRange).select(3, 1);
  EXPECT_LT((y - 0.5).abs().max().item<double>(), 0.5);  // started 1 m away
}

}  // namespace
}  // namespace dtcl::losses
