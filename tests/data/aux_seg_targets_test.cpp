// MapTRv2's auxiliary segmentation ground truth (data/map/aux_seg_targets.h)
// on cases small enough to draw by hand: the BEV pixel formula with numpy's
// truncation, a BEV mask at thickness 1 and 3, a perspective mask through a
// hand-made projection (lines across the image, a line half behind the
// camera, a line wholly behind it), and the masks the loader collates.
#include "data/map/aux_seg_targets.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace dtcl::data::map {
namespace {

// A 4 × 6 canvas over x ∈ [−3, 3), y ∈ [−2, 2): one pixel per metre,
// col = x + 3, row = y + 2.
BevSegSpec small_bev(int thickness) {
  BevSegSpec s;
  s.height = 4;
  s.width = 6;
  s.thickness = thickness;
  s.range = Range2d{-3, -2, 3, 2};
  s.num_classes = 3;
  return s;
}

std::string plane(const std::vector<uint8_t>& m, size_t channel, int h, int w) {
  std::string out;
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c)
      out += m[channel * static_cast<size_t>(h * w) + static_cast<size_t>(r * w + c)] ? '#' : '.';
    out += '\n';
  }
  return out;
}

TEST(AuxSegTargets, NumpyInt32CastTruncatesAndSaturatesToIntMin) {
  EXPECT_EQ(numpy_int32(2.9), 2);
  EXPECT_EQ(numpy_int32(-2.7), -2);
  EXPECT_EQ(numpy_int32(-0.5), 0);
  EXPECT_EQ(numpy_int32(3e9), std::numeric_limits<int32_t>::min());
  EXPECT_EQ(numpy_int32(std::nan("")), std::numeric_limits<int32_t>::min());
}

TEST(AuxSegTargets, BevPixelIsScaledAboutTheCentreThenShiftedByHalfTheCanvas) {
  const auto s = small_bev(1);
  EXPECT_EQ(bev_seg_pixel({0.0, 0.0}, s), (std::array<int, 2>{3, 2}));
  EXPECT_EQ(bev_seg_pixel({-2.5, 1.9}, s), (std::array<int, 2>{0, 3}));
  EXPECT_EQ(bev_seg_pixel({-3.5, -2.5}, s), (std::array<int, 2>{0, 0}));  // −0.5 → 0
  // MapTRv2 nuScenes: 200 × 100 over 30 × 60 m: x = 1.5 m → 100/30 · 1.5 + 50 = 55.
  BevSegSpec n;
  n.range = Range2d{-15, -30, 15, 30};
  EXPECT_EQ(bev_seg_pixel({1.5, -29.99}, n), (std::array<int, 2>{55, 0}));
}

TEST(AuxSegTargets, BevMaskDrawsEveryInstanceIntoItsClassChannel) {
  const std::vector<MapInstance> gt{
      {0, {{-2.5, -1.5}, {2.5, -1.5}}},  // row 0, cols 0..5
      {2, {{0.2, -1.9}, {0.2, 1.9}}},    // col 3, rows 0..3
      {1, {{1.0, 1.0}}},                 // one vertex: skipped
      {5, {{0.0, 0.0}, {1.0, 1.0}}},     // label outside the classes: skipped
  };
  const auto m = bev_seg_mask(gt, small_bev(1));
  ASSERT_EQ(m.size(), 3u * 24u);
  EXPECT_EQ(plane(m, 0, 4, 6), "######\n......\n......\n......\n");
  EXPECT_EQ(plane(m, 1, 4, 6), "......\n......\n......\n......\n");
  EXPECT_EQ(plane(m, 2, 4, 6), "...#..\n...#..\n...#..\n...#..\n");
  // Thickness 3 (MapTRv2's BEV default) is OpenCV's thick line, the very
  // code cv2.polylines runs: a horizontal line at row r covers rows
  // r − 2 .. r + 2 (here rows −2 and −1 are clipped).
  const auto t = bev_seg_mask({gt[0]}, small_bev(3));
  EXPECT_EQ(plane(t, 0, 4, 6), "######\n######\n######\n......\n");
}

// Feature-grid coordinates u = x / y + 2.5, v = 1 + 1.6 / y for a point
// (x, y, −1.6): depth = y, the matrix in image pixels (× 32).
Eigen::Matrix4d toy_model2img() {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.row(0) << 32.0, 32.0 * 2.5, 0.0, 0.0;
  m.row(1) << 0.0, 32.0, -32.0, 0.0;
  m.row(2) << 0.0, 1.0, 0.0, 0.0;
  m(3, 3) = 1.0;
  return m;
}

TEST(AuxSegTargets, PvMaskProjectsTheLinesAtTheirHeightAndDropsPointsBehind) {
  PvSegSpec s;
  s.feat_h = 4;
  s.feat_w = 6;
  s.num_classes = 3;
  // Across the image at y = 4: u = x/4 + 2.5 ∈ [1.5, 3.5], v = 1.4 → row 1, cols 1..3.
  // Along the optical axis from y = −2 to 2: the 100 samples with y > 0 keep,
  // v from 160 (y ≈ 0.01) down to 1.8, u = 2.5·y / (y + 1e-7) → col 2.
  const std::vector<MapInstance> gt{{2, {{-4.0, 4.0}, {4.0, 4.0}}},
                                    {0, {{0.0, -2.0}, {0.0, 2.0}}},
                                    {1, {{-1.0, -3.0}, {1.0, -1.0}}}};  // wholly behind
  const auto m = pv_seg_mask(gt, toy_model2img(), s);
  EXPECT_EQ(plane(m, 2, 4, 6), "......\n.###..\n......\n......\n");
  EXPECT_EQ(plane(m, 0, 4, 6), "......\n..#...\n..#...\n..#...\n");
  EXPECT_EQ(plane(m, 1, 4, 6), "......\n......\n......\n......\n");
}

}  // namespace
}  // namespace dtcl::data::map
