// Projection of ground-plane vectors onto a camera through model2img.
#include <gtest/gtest.h>

#include "vis/camera_overlay.h"
#include "vis/colors.h"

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
  model2cam << 1, 0, 0, 0,   // x right
      0, 0, -1, 0,           // y down (= -z); camera at z = 0
      0, 1, 0, 0,            // z forward (= y)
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

}  // namespace
}  // namespace dtcl::vis
