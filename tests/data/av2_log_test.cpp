// Argoverse 2 log reading on the real av2-api test log (values from
// shared/fixtures/README.md): calibration, poses by exact timestamp,
// sensor indexing and camera synchronisation.
#include <gtest/gtest.h>

#include "av2_fixture_paths.h"
#include "core/error.h"
#include "data/av2/av2_log.h"

namespace dtcl::data::av2 {
namespace {

std::string log_dir() { return test::av2_val_log_dir(); }

TEST(Av2Log, CalibrationOfTheTestLog) {
  DTCL_REQUIRE_FIXTURE(log_dir());
  Calibration c = read_calibration(log_dir());
  EXPECT_EQ(c.sensor2ego.size(), 11u);
  EXPECT_EQ(c.intrinsics.size(), 9u);
  for (const std::string& cam : ring_cameras()) {
    EXPECT_EQ(c.sensor2ego.count(cam), 1u) << cam;
    EXPECT_EQ(c.intrinsics.count(cam), 1u) << cam;
  }
  const CameraIntrinsics& k = c.intrinsics.at("ring_front_center");
  EXPECT_NEAR(k.K(0, 0), 1776.0415, 1e-4);
  EXPECT_NEAR(k.K(1, 1), 1776.0415, 1e-4);
  EXPECT_NEAR(k.K(0, 2), 777.9906, 1e-4);
  EXPECT_NEAR(k.K(1, 2), 1013.5243, 1e-4);
  EXPECT_EQ(k.width, 1550);
  EXPECT_EQ(k.height, 2048);
  EXPECT_EQ(c.intrinsics.at("ring_front_left").width, 2048);
  // Cameras look outwards: ring_front_center's optical axis (camera z)
  // points along ego +x.
  Eigen::Vector3d axis = c.sensor2ego.at("ring_front_center").rotation * Eigen::Vector3d(0, 0, 1);
  EXPECT_GT(axis.x(), 0.99);
}

TEST(Av2Log, PoseByExactTimestamp) {
  DTCL_REQUIRE_FIXTURE(log_dir());
  PoseTable poses(log_dir() + "/city_SE3_egovehicle.feather");
  EXPECT_EQ(poses.size(), 2706u);
  const Pose3& p = poses.at(315966265259836000);
  EXPECT_NEAR(p.rotation.w(), 0.959914, 1e-6);
  EXPECT_NEAR(p.rotation.x(), -0.007446, 1e-6);
  EXPECT_NEAR(p.rotation.y(), -0.021523, 1e-6);
  EXPECT_NEAR(p.rotation.z(), -0.279368, 1e-6);
  EXPECT_NEAR(p.translation.x(), 5223.814, 1e-3);
  EXPECT_NEAR(p.translation.y(), 2385.373, 1e-3);
  EXPECT_NEAR(p.translation.z(), 69.070, 1e-3);
  DTCL_EXPECT_THROW_WITH(poses.at(315966265259836001),
                         log_dir() +
                             "/city_SE3_egovehicle.feather: no ego pose at timestamp "
                             "315966265259836001");
}

TEST(Av2Log, IndexesSweepsAndDropsFramesWithoutImages) {
  DTCL_REQUIRE_FIXTURE(log_dir());
  EXPECT_EQ(list_timestamps(log_dir() + "/sensors/lidar", ".feather"),
            (std::vector<int64_t>{315966265259836000, 315966265360032000}));
  // The test log has no camera images: MapTR discards both frames.
  Av2Log log(log_dir());
  EXPECT_EQ(log.id(), "7fab2350-7eaf-3b7e-a39d-6937a4c1bede");
  EXPECT_EQ(log.city(), "PIT");
  EXPECT_NE(log.map_path().find("log_map_archive_7fab2350"), std::string::npos);
  EXPECT_TRUE(log.frames().empty());
  EXPECT_EQ(log.num_dropped(), 2);
}

TEST(Av2Log, LidarSweepIsEgoFrameXyz) {
  DTCL_REQUIRE_FIXTURE(test::av2_test_data_dir());
  LidarSweep s = read_sweep(test::av2_test_data_dir() +
                            "/sensor_dataset_logs/dummy/sensors/"
                            "lidar/315968663259918000.feather");
  ASSERT_EQ(s.xyz.size(), 6u);
  EXPECT_EQ(s.xyz[0], -22.1875f);
  EXPECT_EQ(s.xyz[1], 20.484375f);
  EXPECT_EQ(s.xyz[3], -20.609375f);
  EXPECT_EQ(s.xyz[4], 19.1875f);
  EXPECT_EQ(s.intensity.size(), 2u);
}

TEST(Av2Sync, ClosestImageWithinTolerance) {
  const std::vector<int64_t> cams = {1000, 51000, 101000};
  const int64_t tol = 16'670;
  EXPECT_EQ(closest_within(cams, 50000, tol), 51000);
  EXPECT_EQ(closest_within(cams, 76000, tol), -1);        // 25 us from both
  EXPECT_EQ(closest_within(cams, 76000, 25'000), 51000);  // tie → earlier
  EXPECT_EQ(closest_within(cams, 1000 - tol, tol), 1000);
  EXPECT_EQ(closest_within(cams, 1000 - tol - 1, tol), -1);
  EXPECT_EQ(closest_within(cams, 200000, tol), -1);
  EXPECT_EQ(closest_within({}, 5, tol), -1);
}

TEST(Av2Log, ExcludedLogs) {
  EXPECT_EQ(excluded_logs().size(), 6u);
  EXPECT_TRUE(is_excluded_log("75e8adad-50a6-3245-8726-5e612db3d165"));
  EXPECT_TRUE(is_excluded_log("453e5558-6363-38e3-bf9b-42b5ba0a6f1d"));
  EXPECT_FALSE(is_excluded_log("7fab2350-7eaf-3b7e-a39d-6937a4c1bede"));
}

}  // namespace
}  // namespace dtcl::data::av2
