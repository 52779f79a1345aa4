// The nuScenes table reader on the real Lyft L5 excerpt (nuScenes schema)
// and on broken databases written by the tests.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/nuscenes/nuscenes_db.h"
#include "nuscenes_world_test_util.h"
#include "test_paths.h"

namespace dtcl::data::nusc {
namespace {
using io::read_file;
using io::write_file_atomic;

std::string lyft_root() {
  return test::fixtures_dir() + "/mmdetection3d/tests/data/lyft/v1.01-train";
}

TEST(NuscenesDb, LoadsTheLyftExcerpt) {
  DTCL_REQUIRE_FIXTURE(lyft_root());
  NuScenesDb db = NuScenesDb::load(lyft_root(), "v1.01-train");
  EXPECT_EQ(db.scenes().size(), 1u);
  EXPECT_EQ(db.samples().size(), 1u);
  EXPECT_EQ(db.sample_data().size(), 10u);
  EXPECT_EQ(db.ego_poses().size(), 7u);
  EXPECT_EQ(db.calibrated_sensors().size(), 10u);
  EXPECT_EQ(db.sensors().size(), 10u);
  const SampleRow& s = db.samples()[0];
  EXPECT_EQ(s.token, "199e3146d98e6a2047bafbc222b92f5b67c4640a69b0d1d35b710242de816679");
  EXPECT_EQ(s.token.size(), 64u);
  EXPECT_EQ(s.timestamp, 1556675185903083);  // float 1556675185903083.2 in the file
  EXPECT_EQ(s.prev, kNone);                  // dangling links
  EXPECT_EQ(s.next, kNone);
  EXPECT_EQ(s.data.size(), 10u);  // every row is a key frame
  EXPECT_EQ(db.location_of(db.scenes()[0]), "Palo Alto");
  // The scene's first_sample_token is absent from the excerpt: the chain
  // falls back to the scene's samples in time order.
  EXPECT_EQ(db.scene_samples(db.scenes()[0]), (std::vector<uint32_t>{0}));
  EXPECT_EQ(db.scenes()[0].nbr_samples, 126);

  const uint32_t sd = db.sample_data_of(0, "CAM_BACK_RIGHT");
  ASSERT_NE(sd, kNone);
  const SampleDataRow& row = db.sample_data()[sd];
  EXPECT_EQ(row.token, "592b4d43a58cfd6a31fa009822dff0f41f2bb8e5e0c331940ff702164cbcd437");
  EXPECT_EQ(row.filename, "images/host-a101_cam2_1240710385883330006.jpeg");
  EXPECT_EQ(row.width, 1920);
  EXPECT_EQ(row.height, 1080);
  EXPECT_EQ(db.channel_of(sd), "CAM_BACK_RIGHT");
  const CalibratedSensorRow& cs = db.calibrated_sensors()[row.calibrated_sensor];
  ASSERT_TRUE(cs.has_intrinsic);
  EXPECT_DOUBLE_EQ(cs.intrinsic[0], 1110.47829059);
  EXPECT_DOUBLE_EQ(cs.intrinsic[2], 958.905559894);
  EXPECT_DOUBLE_EQ(cs.intrinsic[5], 536.375069254);
  EXPECT_DOUBLE_EQ(cs.intrinsic[8], 1.0);
  // Quaternion (w, x, y, z), normalised (it is unit to ~1e-9 in the file).
  const Eigen::Quaterniond& q = cs.sensor2ego.rotation;
  EXPECT_NEAR(q.w(), -0.17256200786146647, 1e-8);
  EXPECT_NEAR(q.x(), 0.19034914621455828, 1e-8);
  EXPECT_NEAR(q.y(), 0.6851587528493052, 1e-8);
  EXPECT_NEAR(q.z(), -0.6815768770815164, 1e-8);
  EXPECT_NEAR(cs.sensor2ego.translation.x(), 1.0367992983909404, 1e-12);
  // Lidar rows have no width/height; LIDAR_TOP is found by channel.
  const uint32_t lidar = db.sample_data_of(0, "LIDAR_TOP");
  ASSERT_NE(lidar, kNone);
  EXPECT_EQ(db.sample_data()[lidar].width, 0);
  EXPECT_FALSE(db.calibrated_sensors()[db.sample_data()[lidar].calibrated_sensor].has_intrinsic);
  EXPECT_EQ(db.sample_data_of(0, "CAM_NOPE"), kNone);
  EXPECT_EQ(db.at("sample_data", row.token), sd);
  DTCL_EXPECT_THROW_WITH(db.at("sample", "feed"), "feed: unknown sample token");
}

TEST(NuscenesDb, WalksSceneChains) {
  const std::string root = test::make_temp_dir("nusc_db");
  test::NuscWorld w;
  w.frames = 4;
  w.write_images = false;
  w.write(root);
  NuScenesDb db = NuScenesDb::load(root, "v1.0-mini");
  ASSERT_EQ(db.scenes().size(), 1u);
  EXPECT_EQ(db.scene_samples(db.scenes()[0]), (std::vector<uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(db.samples()[1].prev, 0u);
  EXPECT_EQ(db.samples()[1].next, 2u);
  EXPECT_EQ(db.scene_by_name("scene-0061"), 0u);
  EXPECT_EQ(db.scene_by_name("scene-9999"), kNone);
}

class NuscenesDbBad : public ::testing::Test {
 protected:
  void SetUp() override {
    root = test::make_temp_dir("nusc_bad");
    test::NuscWorld w;
    w.write_images = false;
    w.write(root);
    dir = root + "/v1.0-mini";
  }
  void replace_in(const std::string& table, const std::string& from, const std::string& to) {
    std::string s = read_file(dir + "/" + table);
    const size_t at = s.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    write_file_atomic(dir + "/" + table, s);
  }
  std::string root, dir;
};

TEST_F(NuscenesDbBad, MissingTable) {
  std::filesystem::remove(dir + "/ego_pose.json");
  DTCL_EXPECT_THROW_WITH(NuScenesDb::load(root, "v1.0-mini"),
                         dir + "/ego_pose.json: table not found");
  DTCL_EXPECT_THROW_WITH(NuScenesDb::load(root, "v9"), root + "/v9: table directory not found");
}

TEST_F(NuscenesDbBad, ZeroQuaternionNamesTheRow) {
  replace_in("ego_pose.json", "\"rotation\":[1.0,0.0,0.0,0.0]", "\"rotation\":[0,0,0,0]");
  DTCL_EXPECT_THROW_WITH(
      NuScenesDb::load(root, "v1.0-mini"),
      dir +
          "/ego_pose.json row ego0000: invalid rotation quaternion (w, x, y, z) = "
          "(0, 0, 0, 0): expected a finite non-zero quaternion");
}

TEST_F(NuscenesDbBad, NanIsMalformedJson) {
  replace_in("calibrated_sensor.json", "[1.0,0.0,1.8]", "[NaN,0.0,1.8]");
  DTCL_EXPECT_THROW_CONTAINS(NuScenesDb::load(root, "v1.0-mini"),
                             dir + "/calibrated_sensor.json: malformed JSON");
}

TEST_F(NuscenesDbBad, UnknownTokenNamesBoth) {
  replace_in("sample_data.json", "\"ego_pose_token\":\"ego0003\"", "\"ego_pose_token\":\"zzz\"");
  DTCL_EXPECT_THROW_WITH(
      NuScenesDb::load(root, "v1.0-mini"),
      dir + "/sample_data.json: row sd0003 refers to unknown ego_pose token 'zzz'");
}

TEST_F(NuscenesDbBad, TruncatedTable) {
  std::string s = read_file(dir + "/sample.json");
  write_file_atomic(dir + "/sample.json", s.substr(0, s.size() / 2));
  DTCL_EXPECT_THROW_CONTAINS(NuScenesDb::load(root, "v1.0-mini"),
                             dir + "/sample.json: malformed JSON");
}

}  // namespace
}  // namespace dtcl::data::nusc
