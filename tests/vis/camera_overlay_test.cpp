// Projection of ground-plane vectors onto a camera through model2img.
#include <gtest/gtest.h>

#include <cmath>

#include "vis/camera_overlay.h"
#include "vis/colors.h"
#include "vis/sample_panel.h"

namespace dtcl::vis {
namespace {

// A 640 x 480 pinhole camera (f = 500 px) at the model origin, 1.5 m above
// the ground, looking forward along model +y.
data::CameraInfo forward_camera() {
  data::CameraInfo cam;
  cam.name = "CAM_FRONT";
  cam.width = 640;
  cam.height = 480;
  Eigen::Matrix4d K = Eigen::Matrix4d::Identity();
  K(0, 0) = K(1, 1) = 500;
  K(0, 2) = 320;
  K(1, 2) = 240;
  Eigen::Matrix4d model2cam;
  model2cam << 1, 0, 0, 0,  // x right
      0, 0, -1, 0,          // y down (= -z); camera at z = 0
      0, 1, 0, 0,           // z forward (= y)
      0, 0, 0, 1;
  cam.model2img = K * model2cam;
  return cam;
}

TEST(CameraOverlay, GroundLineLandsWherePinholeGeometrySays) {
  // The ground is 1.5 m below the camera: a line at y = 10 m projects to
  // v = 240 + 500 * 1.5 / 10 = 315, centred at u = 320.
  std::vector<ScoredInstance> vecs = {{1, 0.9, {{-2, 10}, {2, 10}}},
                                      {0, 0.9, {{-2, -10}, {2, -10}}}};  // behind: not drawn
  cv::Mat img = draw_on_camera(forward_camera(), vecs, -1.5, 0.3);
  ASSERT_EQ(img.cols, 640);
  ASSERT_EQ(img.rows, 480);
  const auto c = class_color(1);
  EXPECT_EQ(img.at<cv::Vec3b>(315, 320), cv::Vec3b(c[0], c[1], c[2]));
  EXPECT_EQ(img.at<cv::Vec3b>(200, 320), cv::Vec3b(90, 90, 90));
  // Nothing of class 0 (behind the camera) anywhere.
  const auto c0 = class_color(0);
  cv::Mat m;
  cv::inRange(img, cv::Scalar(c0[0], c0[1], c0[2]), cv::Scalar(c0[0], c0[1], c0[2]), m);
  EXPECT_EQ(cv::countNonZero(m), 0);
}

TEST(CameraOverlay, TilesCamerasThreePerRow) {
  data::FrameInfo f;
  for (int i = 0; i < 6; ++i) f.cameras.push_back(forward_camera());
  cv::Mat img = draw_on_cameras(f, {}, -1.5, 0.3, 320);
  EXPECT_EQ(img.cols, 960);
  EXPECT_EQ(img.rows, 480);
}

TEST(CameraOverlay, GroundHeightBelowTheModelOrigin) {
  data::FrameInfo f;
  EXPECT_DOUBLE_EQ(ground_height(f), 0.0);  // model frame = ego frame
  // nuScenes-like LIDAR_TOP: 1.84 m up, rotated 90 degrees about z.
  f.model2ego = Pose3::from_wxyz({std::sqrt(0.5), 0, 0, std::sqrt(0.5)}, {0.94, 0.0, 1.84});
  EXPECT_NEAR(ground_height(f), -1.84, 1e-12);
  // Tilted 60 degrees about x: the ground is 1.84 / cos(60) = 3.68 m away
  // along the model z axis.
  f.model2ego = Pose3::from_wxyz({std::cos(M_PI / 6), std::sin(M_PI / 6), 0, 0}, {0, 0, 1.84});
  EXPECT_NEAR(ground_height(f), -3.68, 1e-9);
}

TEST(SamplePanel, CamerasScaledToTheBevHeightBesidePredictionAndGt) {
  data::FrameInfo f;
  for (int i = 0; i < 6; ++i) f.cameras.push_back(forward_camera());
  BevView view;  // 30 x 60 m at 10 px/m: 300 x 600 per BEV panel
  const std::vector<ScoredInstance> preds = {{1, 0.9, {{-2, 10}, {2, 10}}}};
  const std::vector<MapInstance> gts = {{1, {{-2, 10}, {2, 10}}}};
  // Cameras: 3 x 480 wide, 2 x 360 high (480 / 640 * 480) -> 1440 x 720,
  // scaled to 600 high: 1200 wide.
  cv::Mat with_gt = draw_sample_panel(f, preds, &gts, view, 0.3);
  EXPECT_EQ(with_gt.rows, 600);
  EXPECT_EQ(with_gt.cols, 1200 + 2 * 300);
  cv::Mat raw = draw_sample_panel(f, preds, nullptr, view, 0.3);
  EXPECT_EQ(raw.cols, 1200 + 300);
}

}  // namespace
}  // namespace dtcl::vis
