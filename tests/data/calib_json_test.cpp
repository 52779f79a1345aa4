// The calibration JSON of raw-input inference: projections derived by hand,
// a dataset frame written and read back to the same matrices, the single
// frame sample, and the error texts of malformed files.
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "data/calib/calib_json.h"
#include "test_paths.h"

namespace dtcl::data {
namespace {

using nlohmann::json;

const std::vector<std::string> kCams{"CAM_A", "CAM_B"};
const std::vector<std::string> kImages{"/img/a.jpg", "/img/b.jpg"};

json identity_pose(double tz = 0.0) {
  return {{"rotation", {1.0, 0.0, 0.0, 0.0}}, {"translation", {0.0, 0.0, tz}}};
}

// Model frame 1.8 m above the ego origin; both cameras 2.8 m above it
// (1 m above the model frame), axes aligned with the model frame.
json valid_calib() {
  json cam = {{"name", "CAM_A"},
              {"width", 200},
              {"height", 100},
              {"intrinsics", {{100.0, 0.0, 50.0}, {0.0, 100.0, 40.0}, {0.0, 0.0, 1.0}}},
              {"sensor2ego", identity_pose(2.8)}};
  json cam_b = cam;
  cam_b["name"] = "CAM_B";
  return {{"format", "dtcl-calib-1"},
          {"token", "frame0"},
          {"ego2global", identity_pose()},
          {"lidar2ego", identity_pose(1.8)},
          {"cameras", {cam, cam_b}}};
}

FrameInfo parse(const json& j) { return frame_from_calib_json(j, "calib.json", kImages, kCams); }

TEST(CalibJson, ProjectionDerivedByHand) {
  const FrameInfo f = parse(valid_calib());
  EXPECT_EQ(f.token, "frame0");
  ASSERT_EQ(f.cameras.size(), 2u);
  const CameraInfo& c = f.cameras[0];
  EXPECT_EQ(c.image_path, "/img/a.jpg");
  EXPECT_EQ(c.width, 200);
  EXPECT_NEAR(c.cam2model.translation.z(), 1.0, 1e-12);
  // Model point (0.5, 0.2, 3.0) is (0.5, 0.2, 2.0) in the camera:
  // u = 100 * 0.5 / 2 + 50 = 75, v = 100 * 0.2 / 2 + 40 = 50.
  const Eigen::Vector4d q = c.model2img * Eigen::Vector4d(0.5, 0.2, 3.0, 1.0);
  EXPECT_NEAR(q.x() / q.z(), 75.0, 1e-9);
  EXPECT_NEAR(q.y() / q.z(), 50.0, 1e-9);
  EXPECT_NEAR(q.z(), 2.0, 1e-12);
}

TEST(CalibJson, Sensor2LidarAndLidar2ImgForms) {
  json j = valid_calib();
  j.erase("lidar2ego");
  for (json& c : j["cameras"]) {
    c.erase("sensor2ego");
    c["sensor2lidar"] = identity_pose(1.0);
  }
  j["cameras"][1]["lidar2img"] = {{1, 0, 0, 0}, {0, 2, 0, 0}, {0, 0, 3, 0}, {0, 0, 0, 1}};
  const FrameInfo f = parse(j);
  const Eigen::Vector4d q = f.cameras[0].model2img * Eigen::Vector4d(0.5, 0.2, 3.0, 1.0);
  EXPECT_NEAR(q.x() / q.z(), 75.0, 1e-9);
  EXPECT_DOUBLE_EQ(f.cameras[1].model2img(1, 1), 2.0);
  EXPECT_DOUBLE_EQ(f.cameras[1].model2img(2, 2), 3.0);
}

TEST(CalibJson, DatasetFrameRoundTrips) {
  FrameInfo f;
  f.token = "tok";
  f.model2ego = Pose3::from_wxyz({0.7, 0.1, -0.2, 0.68}, {0.9, 0.1, 1.84});
  f.ego2global = Pose3::from_wxyz({0.3, 0.0, 0.0, 0.95}, {400.5, 1100.25, 0.0});
  const Pose3 global2model = (f.ego2global * f.model2ego).inverse();
  for (size_t i = 0; i < kCams.size(); ++i) {
    CameraInfo c;
    c.name = kCams[i];
    c.image_path = kImages[i];
    c.width = 1600;
    c.height = 900;
    c.intrinsics << 1266.4, 0, 816.3, 0, 1266.4, 491.5, 0, 0, 1;
    c.cam2ego =
        Pose3::from_wxyz({0.5, -0.5, 0.5 + 0.1 * static_cast<double>(i), -0.5}, {1.7, 0.01, 1.5});
    c.ego2global =
        Pose3::from_wxyz({0.3, 0.0, 0.0, 0.95}, {400.6 + static_cast<double>(i), 1100.3, 0.0});
    c.cam2model = global2model * c.ego2global * c.cam2ego;
    Eigen::Matrix4d k4 = Eigen::Matrix4d::Identity();
    k4.topLeftCorner<3, 3>() = c.intrinsics;
    c.model2img = k4 * c.cam2model.inverse().matrix();
    f.cameras.push_back(c);
  }
  const std::string path = test::make_temp_dir("calib_json") + "/calib.json";
  write_calib_json(path, f);
  const FrameInfo g = read_calib_json(path, kImages, kCams);
  EXPECT_EQ(g.token, "tok");
  ASSERT_EQ(g.cameras.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(g.cameras[i].model2img.isApprox(f.cameras[i].model2img, 1e-12)) << i;
    EXPECT_TRUE(g.cameras[i].cam2model.matrix().isApprox(f.cameras[i].cam2model.matrix(), 1e-12));
    EXPECT_TRUE(g.cameras[i].intrinsics.isApprox(f.cameras[i].intrinsics, 0.0));
  }
  EXPECT_TRUE(g.ego2global.matrix().isApprox(f.ego2global.matrix(), 1e-12));
}

TEST(CalibJson, SingleFrameSampleRepeatsTheFrameWithoutMotion) {
  const FrameInfo f = parse(valid_calib());
  const Sample s = single_frame_sample(f, 2);
  ASSERT_EQ(s.history.size(), 2u);
  EXPECT_EQ(s.history[1].token, "frame0");
  EXPECT_TRUE(s.history2current[0].matrix().isApprox(Eigen::Matrix4d::Identity(), 1e-12));
  EXPECT_NEAR(s.history2current_se2[1].theta, 0.0, 1e-12);
  EXPECT_TRUE(s.gt.empty());
  EXPECT_EQ(s.history_gt.size(), 2u);
}

TEST(CalibJson, ErrorsNameTheKeyAndTheExpectedForm) {
  json j = valid_calib();
  j.erase("ego2global");
  DTCL_EXPECT_THROW_WITH(parse(j), "calib.json: ego2global: missing key");

  j = valid_calib();
  j["cameras"][1].erase("intrinsics");
  DTCL_EXPECT_THROW_WITH(parse(j), "calib.json: cameras[1].intrinsics: missing key");

  j = valid_calib();
  j["cameras"][0]["intrinsics"] = {{100.0, 0.0, 50.0}, {0.0, 100.0, 40.0}};
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: cameras[0].intrinsics: expected a 3x3 array of numbers "
                         "(3 rows of 3), got an array of 2");

  j = valid_calib();
  j["cameras"][0]["intrinsics"][2] = {0.0, 1.0};
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: cameras[0].intrinsics[2]: expected a 3x3 array of numbers "
                         "(3 rows of 3), got an array of 2");

  j = valid_calib();
  j["cameras"][0]["sensor2ego"]["translation"] = {0.0, 1.0};
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: cameras[0].sensor2ego.translation: expected an array of 3 "
                         "numbers, got an array of 2");

  j = valid_calib();
  j["ego2global"]["rotation"] = {2.0, 0.0, 0.0, 0.0};
  DTCL_EXPECT_THROW_WITH(
      parse(j),
      "calib.json: ego2global.rotation: expected a unit quaternion [w, x, y, z], "
      "got norm² 4.000000");

  j = valid_calib();
  j["cameras"][1]["name"] = "CAM_C";
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: cameras[1].name: expected \"CAM_B\" (data.cameras[1]), got "
                         "\"CAM_C\"");

  j = valid_calib();
  j["cameras"][0]["sensor2lidar"] = identity_pose();
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: cameras[0]: expected exactly one of \"sensor2ego\" and "
                         "\"sensor2lidar\", got both");

  j = valid_calib();
  j.erase("lidar2ego");
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: lidar2ego: missing key (needed by cameras[0].sensor2ego)");

  j = valid_calib();
  j["cameras"].erase(1);
  DTCL_EXPECT_THROW_WITH(parse(j),
                         "calib.json: cameras: expected an array of 2 cameras (data.cameras: "
                         "CAM_A, CAM_B), got an array of 1");
}

TEST(CalibJson, WrongNumberOfImagesIsAUsageError) {
  DTCL_EXPECT_THROW_WITH(
      frame_from_calib_json(valid_calib(), "calib.json", {"/img/a.jpg"}, kCams),
      "--image: expected 2 images, one per camera in data.cameras order (CAM_A, CAM_B), got 1");
}

TEST(CalibJson, UnreadableAndMalformedFiles) {
  DTCL_EXPECT_THROW_WITH(read_calib_json("/nonexistent/calib.json", kImages, kCams),
                         "/nonexistent/calib.json: cannot open the calibration file");
  const std::string path = test::make_temp_dir("calib_json_bad") + "/bad.json";
  { std::ofstream(path) << "{\"cameras\": ["; }
  DTCL_EXPECT_THROW_CONTAINS(read_calib_json(path, kImages, kCams), path + ": malformed JSON: ");
}

}  // namespace
}  // namespace dtcl::data
