// Fixed-number resampling, equivalent orderings (pattern v2) and raster
// targets, against hand-derived values.
#include <gtest/gtest.h>

#include <cmath>

#include "data/map/instance_targets.h"
#include "data/map/raster_targets.h"

namespace dtcl::data::map {
namespace {

void expect_line(const Polyline& got, const Polyline& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i].x, want[i].x, 1e-12) << i;
    EXPECT_NEAR(got[i].y, want[i].y, 1e-12) << i;
  }
}

TEST(MapTargets, FixedNumPointsResamplesAndClamps) {
  // (0,0) → (20,0), 3 points at 0, 10, 20 m; x clamped to 15.
  expect_line(fixed_num_points({{0, 0}, {20, 0}}, 3, Range2d{}), {{0, 0}, {10, 0}, {15, 0}});
  // y clamps at -30.
  expect_line(fixed_num_points({{0, -40}, {0, 0}}, 2, Range2d{}), {{0, -30}, {0, 0}});
}

TEST(MapTargets, OpenLineHasForwardAndReversedThenPadding) {
  std::mt19937_64 rng(1);
  auto p = equivalent_orderings({{0, 0}, {3, 0}}, 4, 19, Range2d{}, rng);
  ASSERT_EQ(p.size(), 19u);
  expect_line(p[0], {{0, 0}, {1, 0}, {2, 0}, {3, 0}});
  expect_line(p[1], {{3, 0}, {2, 0}, {1, 0}, {0, 0}});
  for (size_t i = 2; i < 19; ++i)
    for (const Point2& q : p[i]) {
      EXPECT_EQ(q.x, kOrderingPadding);
      EXPECT_EQ(q.y, kOrderingPadding);
    }
  EXPECT_EQ(num_orderings({{0, 0}, {3, 0}}), 2);
}

TEST(MapTargets, ClosedRingShiftsOverRawVertices) {
  // Square of side 2 (perimeter 8), 5 points at 0, 2, 4, 6, 8 m: the
  // vertices. Shift s = np.roll of the 4 open vertices by s, re-closed.
  const Polyline sq{{0, 0}, {2, 0}, {2, 2}, {0, 2}, {0, 0}};
  std::mt19937_64 rng(1);
  auto p = equivalent_orderings(sq, 5, 19, Range2d{}, rng);
  EXPECT_EQ(num_orderings(sq), 4);
  expect_line(p[0], sq);
  expect_line(p[1], {{0, 2}, {0, 0}, {2, 0}, {2, 2}, {0, 2}});
  expect_line(p[2], {{2, 2}, {0, 2}, {0, 0}, {2, 0}, {2, 2}});
  expect_line(p[3], {{2, 0}, {2, 2}, {0, 2}, {0, 0}, {2, 0}});
  EXPECT_EQ(p[4][0].x, kOrderingPadding);
  // A shift that does not fall on a sampled distance: 3 points at 0, 4, 8.
  auto q = equivalent_orderings(sq, 3, 19, Range2d{}, rng);
  expect_line(q[1], {{0, 2}, {2, 0}, {0, 2}});
}

TEST(MapTargets, MoreThanNineteenShiftsAreSubsampledBySeed) {
  Polyline ring;
  for (int k = 0; k < 24; ++k) ring.push_back({std::cos(k * M_PI / 12), std::sin(k * M_PI / 12)});
  ring.push_back(ring.front());
  std::mt19937_64 a(7), b(7), c(8);
  auto pa = equivalent_orderings(ring, 20, 19, Range2d{}, a);
  auto pb = equivalent_orderings(ring, 20, 19, Range2d{}, b);
  auto pc = equivalent_orderings(ring, 20, 19, Range2d{}, c);
  ASSERT_EQ(pa.size(), 19u);
  bool same_c = true;
  for (size_t i = 0; i < 19; ++i) {
    expect_line(pa[i], pb[i]);
    EXPECT_NE(pa[i][0].x, kOrderingPadding);              // no padding: 24 > 19 real rows
    EXPECT_NEAR(pa[i].front().x, pa[i].back().x, 1e-12);  // each row closed
    same_c = same_c && pa[i][0] == pc[i][0];
  }
  EXPECT_FALSE(same_c);
  // Every row starts at a raw vertex (a shift over raw vertices).
  for (const Polyline& r : pa) {
    bool on_vertex = false;
    for (const Point2& v : ring)
      on_vertex = on_vertex || (std::abs(v.x - r[0].x) < 1e-12 && std::abs(v.y - r[0].y) < 1e-12);
    EXPECT_TRUE(on_vertex);
  }
}

TEST(MapTargets, PixelsTruncateLikeNumpy) {
  RasterSpec s;
  EXPECT_EQ(to_pixel({-15, -30}, s), (std::array<int, 2>{0, 0}));
  EXPECT_EQ(to_pixel({0, 0}, s), (std::array<int, 2>{50, 100}));
  EXPECT_EQ(to_pixel({14.99, 29.99}, s), (std::array<int, 2>{99, 199}));
  EXPECT_EQ(to_pixel({-14.9, 0.1}, s), (std::array<int, 2>{0, 100}));
}

TEST(MapTargets, RasterOfADividerAndACrossing) {
  RasterSpec s;
  s.thickness = 1;
  // Divider along y = 0 → row 100, every column 0..99.
  MapInstance div{0, {{-15, 0}, {14.99, 0}}};
  // Crossing 10 m × 2 m: its two 10 m edges become two raster vectors.
  MapInstance ped{1, {{-5, 10}, {5, 10}, {5, 12}, {-5, 12}, {-5, 10}}};
  RasterTargets r = rasterize_instances({div, ped}, s);
  ASSERT_EQ(r.instance_masks.size(), 4u);  // empty channel + 1 + 2
  EXPECT_EQ(r.labels, (std::vector<int>{0, 1, 1}));
  for (uint8_t v : r.instance_masks[0]) EXPECT_EQ(v, 0);
  for (int c = 0; c < 100; ++c) {
    EXPECT_EQ(r.instance_masks[1][100 * 100 + c], 1) << c;
    EXPECT_EQ(r.semantic_mask[100 * 100 + c], 1) << c;
  }
  // Edge y = 10 → row int(40 * 200 / 60) = 133; y = 12 → row 140.
  EXPECT_EQ(r.semantic_mask[133 * 100 + 50], 2);
  EXPECT_EQ(r.semantic_mask[140 * 100 + 50], 2);
  EXPECT_EQ(r.semantic_mask[136 * 100 + 50], 0);  // the short edges are not drawn
  EXPECT_EQ(r.semantic_mask[136 * 100 + 33], 0);
  size_t on = 0;
  for (uint8_t v : r.instance_masks[2]) on += v;
  EXPECT_EQ(on, 34u);  // cols 33..66 on one row
}

}  // namespace
}  // namespace dtcl::data::map
