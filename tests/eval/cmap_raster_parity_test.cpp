// Pedestrian-crossing masks against PIL's polygon fill, which MapTracker
// uses (golden masks from Debian's Pillow 9.4 by
// tools/make_pil_polygon_masks.py: 120 crossing-like rings of 5 and 20
// vertices, inside and across the canvas edges). Our fill reconstructs
// PIL's scanline rules (instance_raster.cpp); every mask must be identical.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/consistency/instance_raster.h"
#include "test_paths.h"

namespace dtcl::eval {
namespace {

TEST(CmapRasterParity, PolygonFillAgreesWithPil) {
  std::ifstream f(test::source_dir() + "/tests/eval/data/pil_polygon_masks.json");
  ASSERT_TRUE(f.good());
  const nlohmann::json j = nlohmann::json::parse(f);
  RasterGrid g;
  ASSERT_EQ(j["width"].get<int>(), g.width);
  ASSERT_EQ(j["height"].get<int>(), g.height);
  int exact = 0, n = 0;
  double min_iou = 1.0;
  int64_t diff_px = 0, total_px = 0;
  for (const auto& c : j["cases"]) {
    Polyline pts;
    for (const auto& p : c["pts"]) pts.push_back({p[0].get<double>(), p[1].get<double>()});
    cv::Mat pil = cv::Mat::zeros(g.height, g.width, CV_8U);
    for (int64_t i : c["px"])
      pil.at<uint8_t>(static_cast<int>(i / g.width), static_cast<int>(i % g.width)) = 1;
    if (cv::countNonZero(pil) < kSmallMaskPixels) {  // MapTracker dilates small masks
      cv::Mat d;
      cv::dilate(pil, d, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
      pil = d;
    }
    const InstanceMask m = draw_polygon_mask(pts, g);
    cv::Mat ours = cv::Mat::zeros(g.height, g.width, CV_8U);
    for (int y = 0; y < m.h; ++y)
      for (int x = 0; x < m.w; ++x)
        ours.at<uint8_t>(m.y0 + y, m.x0 + x) = m.px[static_cast<size_t>(y * m.w + x)];
    const int inter = cv::countNonZero(ours & pil), uni = cv::countNonZero(ours | pil);
    const int diff = uni - inter;
    ++n;
    if (uni == 0) {
      ++exact;
      continue;
    }
    exact += diff == 0 ? 1 : 0;
    diff_px += diff;
    total_px += uni;
    min_iou = std::min(min_iou, static_cast<double>(inter) / uni);
  }
  std::cout << "polygon masks identical to PIL's: " << exact << " of " << n << "; min IoU "
            << min_iou << "; differing pixels " << diff_px << " of " << total_px << "\n";
  EXPECT_EQ(n, 120);
  EXPECT_EQ(exact, n);
  EXPECT_EQ(diff_px, 0);
}

}  // namespace
}  // namespace dtcl::eval
