// The camera pipeline on the real nuScenes CAM_BACK_LEFT image and on
// broken files; the LiDAR reader on the real LIDAR_TOP sweep; depth maps.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/pipeline/image_pipeline.h"
#include "data/pipeline/lidar_depth.h"
#include "test_paths.h"

namespace dtcl::data::pipeline {
namespace {

std::string nusc_dir() { return test::fixtures_dir() + "/mmdetection3d/tests/data/nuscenes"; }
std::string cam_image() {
  return nusc_dir() +
         "/samples/CAM_BACK_LEFT/"
         "n015-2018-07-18-11-07-57+0800__CAM_BACK_LEFT__1531883530447423.jpg";
}

TEST(PipelineImage, GeometryOfTheNuscenesSetting) {
  ImageGeometry g = image_geometry(1600, 900, ImageOptions{});
  EXPECT_EQ(g.resized_w, 800);
  EXPECT_EQ(g.resized_h, 450);
  EXPECT_EQ(g.padded_w, 800);
  EXPECT_EQ(g.padded_h, 480);
  EXPECT_DOUBLE_EQ(g.img_aug(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(g.img_aug(1, 1), 0.5);
  EXPECT_DOUBLE_EQ(g.img_aug(2, 2), 1.0);
  EXPECT_EQ(jpeg_reduction(0.5), 2);
  EXPECT_EQ(jpeg_reduction(0.3), 2);
  EXPECT_EQ(jpeg_reduction(0.25), 4);
  EXPECT_EQ(jpeg_reduction(1.0), 1);
  ImageOptions av2;
  av2.scale = 0.3;
  ImageGeometry a = image_geometry(2048, 2048, av2);
  EXPECT_EQ(a.resized_w, 614);
  EXPECT_EQ(a.padded_w, 640);
}

TEST(PipelineImage, RealCameraImageDecodesResizesPadsAndNormalises) {
  DTCL_REQUIRE_FIXTURE(cam_image());
  ImageOptions opt;
  ImageGeometry g = image_geometry(1600, 900, opt);
  std::vector<float> chw(static_cast<size_t>(3 * g.padded_h * g.padded_w));
  load_image(cam_image(), opt, nullptr, chw.data(), g);
  const size_t plane = static_cast<size_t>(g.padded_h * g.padded_w);
  // Padding rows 450..479 are 0 in every channel.
  for (int c = 0; c < 3; ++c)
    for (int y = 450; y < 480; ++y)
      for (int x = 0; x < 800; x += 97) EXPECT_EQ(chw[c * plane + y * 800 + x], 0.0f);
  // Compare with a full-size decode + area resize, normalised by hand.
  cv::Mat full = cv::imread(cam_image(), cv::IMREAD_COLOR);
  ASSERT_EQ(full.cols, 1600);
  ASSERT_EQ(full.rows, 900);
  cv::Mat half;
  cv::resize(full, half, cv::Size(800, 450), 0, 0, cv::INTER_AREA);
  double err = 0.0;
  int n = 0;
  for (int y = 0; y < 450; y += 7)
    for (int x = 0; x < 800; x += 7) {
      const cv::Vec3b p = half.at<cv::Vec3b>(y, x);
      const double r = (p[2] - 123.675) / 58.395;
      err += std::abs(chw[static_cast<size_t>(y * 800 + x)] - r);
      ++n;
    }
  EXPECT_LT(err / n, 0.05);  // DCT-domain downscale vs area resize: ~1 grey level
}

TEST(PipelineImage, PhotometricDistortionIsSeeded) {
  DTCL_REQUIRE_FIXTURE(cam_image());
  ImageOptions opt;
  opt.photometric = true;
  ImageGeometry g = image_geometry(1600, 900, opt);
  const size_t n = static_cast<size_t>(3 * g.padded_h * g.padded_w);
  std::vector<float> a(n), b(n), c(n), plain(n);
  std::mt19937_64 ra(3), rb(3), rc(4);
  load_image(cam_image(), opt, &ra, a.data(), g);
  load_image(cam_image(), opt, &rb, b.data(), g);
  load_image(cam_image(), opt, &rc, c.data(), g);
  load_image(cam_image(), opt, nullptr, plain.data(), g);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_EQ(a[static_cast<size_t>(470 * 800)], 0.0f);  // padding untouched
}

TEST(PipelineImage, BadImagesAreRefusedWithTheirPath) {
  DTCL_REQUIRE_FIXTURE(cam_image());
  const std::string dir = test::make_temp_dir("pipe_img");
  ImageOptions opt;
  ImageGeometry g = image_geometry(1600, 900, opt);
  std::vector<float> buf(static_cast<size_t>(3 * g.padded_h * g.padded_w));
  DTCL_EXPECT_THROW_WITH(load_image(dir + "/none.jpg", opt, nullptr, buf.data(), g),
                         dir + "/none.jpg: image file not found");
  const std::string jpg = io::read_file(cam_image());
  io::write_file_atomic(dir + "/cut.jpg", jpg.substr(0, jpg.size() / 2));
  DTCL_EXPECT_THROW_WITH(load_image(dir + "/cut.jpg", opt, nullptr, buf.data(), g),
                         dir + "/cut.jpg: truncated JPEG (no end-of-image marker)");
  io::write_file_atomic(dir + "/text.jpg", "not an image");
  DTCL_EXPECT_THROW_WITH(load_image(dir + "/text.jpg", opt, nullptr, buf.data(), g),
                         dir + "/text.jpg: cannot decode image (not a JPEG or PNG?)");
  ImageGeometry wrong = image_geometry(1920, 1080, opt);
  std::vector<float> buf2(static_cast<size_t>(3 * wrong.padded_h * wrong.padded_w));
  DTCL_EXPECT_THROW_WITH(
      load_image(cam_image(), opt, nullptr, buf2.data(), wrong),
      cam_image() + ": image is 1600x900 (decoded at 1/2), the table says 1920x1080");
}

TEST(PipelineLidar, RealSweepReadsToTheListedFirstPoint) {
  DTCL_REQUIRE_FIXTURE(nusc_dir());
  const std::string p =
      nusc_dir() +
      "/samples/LIDAR_TOP/n015-2018-08-02-17-16-37+0800__LIDAR_TOP__1533201470948018.pcd.bin";
  std::vector<LidarPoint> pts = read_pcd_bin(p);
  ASSERT_EQ(pts.size(), 100u);
  EXPECT_NEAR(pts[0][0], -3.088, 1e-3);
  EXPECT_NEAR(pts[0][1], -0.369, 1e-3);
  EXPECT_NEAR(pts[0][2], -1.850, 1e-3);
  EXPECT_FLOAT_EQ(pts[0][3], 1.0f);
  EXPECT_FLOAT_EQ(pts[0][4], 0.0f);
  const std::string dir = test::make_temp_dir("pipe_pcd");
  io::write_file_atomic(dir + "/bad.pcd.bin", std::string(21, '\0'));
  DTCL_EXPECT_THROW_WITH(
      read_pcd_bin(dir + "/bad.pcd.bin"),
      dir + "/bad.pcd.bin: size 21 bytes is not a multiple of 20 (5 float32 per point)");
  DTCL_EXPECT_THROW_WITH(read_pcd_bin(dir + "/none.bin"), dir + "/none.bin: LiDAR sweep not found");
}

TEST(PipelineLidar, DepthMapKeepsTheNearestReturnInRange) {
  // Model frame = camera frame; K with f = 10, c = (5, 4) on a 10 × 8 image.
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
  P(0, 0) = 10;
  P(1, 1) = 10;
  P(0, 2) = 5;
  P(1, 2) = 4;
  std::vector<LidarPoint> pts{
      {0.0f, 0.0f, 5.0f, 0, 0},     // → pixel (5, 4), depth 5
      {0.0f, 0.0f, 3.0f, 0, 0},     // same pixel, nearer: kept
      {0.0f, 0.0f, 0.5f, 0, 0},     // too near
      {0.0f, 0.0f, 35.0f, 0, 0},    // 35 m excluded
      {-0.25f, 0.0f, 10.0f, 0, 0},  // u = 4.75 → 5: same pixel, farther
      {-2.5f, 0.0f, 10.0f, 0, 0},   // u = 2.5 → 2 (half to even)
      {10.0f, 0.0f, 5.0f, 0, 0},    // u = 25: outside
  };
  std::vector<float> d(80);
  EXPECT_EQ(depth_map(pts, P, 8, 10, 1.0, 35.0, d.data()), 2);
  EXPECT_FLOAT_EQ(d[4 * 10 + 5], 3.0f);
  EXPECT_FLOAT_EQ(d[4 * 10 + 2], 10.0f);
  float sum = 0;
  for (float v : d) sum += v;
  EXPECT_FLOAT_EQ(sum, 13.0f);
}

}  // namespace
}  // namespace dtcl::data::pipeline
