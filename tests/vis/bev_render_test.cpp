// BEV pictures, rasters, scene merging and video writing.
#include <gtest/gtest.h>

#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "test_paths.h"
#include "vis/bev_render.h"
#include "vis/colors.h"

namespace dtcl::vis {
namespace {

bool is_white(const cv::Mat& img, int row, int col) {
  return img.at<cv::Vec3b>(row, col) == cv::Vec3b(255, 255, 255);
}

TEST(BevView, ForwardIsUpAndEgoAtCentre) {
  BevView v;  // 30 x 60 m at 10 px/m
  EXPECT_EQ(v.width(), 300);
  EXPECT_EQ(v.height(), 600);
  EXPECT_EQ(v.to_pixel({-15, 30}), cv::Point2d(0, 0));
  EXPECT_EQ(v.to_pixel({0, 0}), cv::Point2d(150, 300));
  EXPECT_EQ(v.to_pixel({15, -30}), cv::Point2d(300, 600));
}

TEST(Rasterize, DrawsEachClassInItsOwnMask) {
  BevView v;
  std::vector<ScoredInstance> vecs = {{0, 0.9, {{-5, 10}, {5, 10}}},     // row 200, cols 100..250
                                      {2, 0.1, {{-5, -10}, {5, -10}}}};  // below the threshold
  auto masks = rasterize(vecs, 3, v, 0.3);
  ASSERT_EQ(masks.size(), 3u);
  EXPECT_EQ(masks[0].at<uchar>(200, 150), 255);
  EXPECT_EQ(masks[0].at<uchar>(300, 150), 0);
  EXPECT_EQ(cv::countNonZero(masks[1]), 0);
  EXPECT_EQ(cv::countNonZero(masks[2]), 0);
  // ~100 px long, 2 px wide.
  EXPECT_GT(cv::countNonZero(masks[0]), 150);
  EXPECT_LT(cv::countNonZero(masks[0]), 350);
  cv::Mat pic = raster_picture(masks);
  const auto c = class_color(0);
  EXPECT_EQ(pic.at<cv::Vec3b>(200, 150), cv::Vec3b(c[0], c[1], c[2]));
}

TEST(DrawBev, PredictionsBesideGtWithScoreThreshold) {
  BevView v;
  std::vector<ScoredInstance> preds = {{0, 0.9, {{-10, 20}, {10, 20}}},
                                       {1, 0.2, {{-10, -20}, {10, -20}}}};
  std::vector<MapInstance> gts = {{2, {{-10, -20}, {10, -20}}}};
  cv::Mat img = draw_pred_beside_gt(preds, gts, v, 0.3);
  EXPECT_EQ(img.cols, 600);
  EXPECT_EQ(img.rows, 600);
  EXPECT_FALSE(is_white(img, 100, 150));  // the kept prediction (y = 20 m)
  EXPECT_TRUE(is_white(img, 500, 150));   // the hidden one (score 0.2)
  EXPECT_FALSE(is_white(img, 500, 450));  // the GT in the right panel
  const auto c = class_color(2);
  EXPECT_EQ(img.at<cv::Vec3b>(500, 450), cv::Vec3b(c[0], c[1], c[2]));
}

TEST(MergeScene, AccumulatesFramesInTheGlobalFrame) {
  // Two frames 10 m apart along global x, each seeing the same global line
  // y = 5, x in [0, 20] in its own frame.
  SceneFrame a, b;
  a.model2global.translation = {0, 0, 0};
  b.model2global.translation = {10, 0, 0};
  a.vectors = {{0, 0.9, {{0, 5}, {20, 5}}}};
  b.vectors = {{0, 0.9, {{-10, 5}, {10, 5}}}};
  cv::Mat img = merge_scene({a, b}, 10.0, 0.3);
  // Extent x in [0, 20], y in [0, 5], plus 5 m margins.
  EXPECT_EQ(img.cols, 300);
  EXPECT_EQ(img.rows, 150);
  // Global (10, 5) -> pixel (150, 50): both frames drew there.
  EXPECT_FALSE(is_white(img, 50, 150));
  EXPECT_TRUE(is_white(img, 120, 150));
  EXPECT_EQ(merge_scene({}, 10.0, 0.3).total(), 1u);
}

TEST(WriteVideo, WritesEveryFrame) {
  const std::string path = test::make_temp_dir("vis_video") + "/scene.avi";
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 3; ++i) frames.emplace_back(64, 48, CV_8UC3, cv::Scalar(i * 80, 0, 0));
  write_video(frames, path, 2.0);
  cv::VideoCapture cap(path);
  ASSERT_TRUE(cap.isOpened());
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) ++n;
  EXPECT_EQ(n, 3);
  DTCL_EXPECT_THROW_WITH(write_video({}, path, 2.0), path + ": no frames to write");
}

}  // namespace
}  // namespace dtcl::vis
