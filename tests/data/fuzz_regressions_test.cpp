// Inputs found by the fuzz targets of fuzz/ (docs/reliability.md), reduced by
// hand: each once crashed, hung or over-allocated a dataset-file parser and
// must now give dtcl::Error naming the file, or be read.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "data/calib/calib_json.h"
#include "data/map/nusc_map.h"
#include "data/nuscenes/nuscenes_db.h"
#include "test_paths.h"

namespace dtcl::data {
namespace {

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// dtcl_fuzz_calib: a number beyond the double range made nlohmann::json
// throw out_of_range (406), which is not a parse_error, so it escaped the
// reader as an unexpected exception (std::terminate in the CLI).
TEST(FuzzRegressions, CalibNumberOutOfRangeIsADataError) {
  const std::string dir = test::make_temp_dir("fuzz_calib");
  const std::string path = write_file(dir, "calib.json", R"({"format": "dtcl-calib-1",
      "ego2global": {"rotation": [1, 0, 0, 0], "translation": [188E7089, 0, 0]}, "cameras": []})");
  try {
    (void)read_calib_json(path, {}, {});
    FAIL() << "expected dtcl::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kData);
    EXPECT_EQ(e.where(), path);
    EXPECT_NE(e.message().find("malformed JSON"), std::string::npos) << e.message();
    EXPECT_NE(e.message().find("number overflow"), std::string::npos) << e.message();
  }
}

// dtcl_fuzz_nusc_map: a node at x = -5.2e42 made the map's grid index
// convert 1e41 cells to int (undefined behaviour; in practice a negative
// size and a failed multi-gigabyte allocation). The grid now coarsens to at
// most 256 cells a side; the near divider is still found, and a patch far
// outside the map finds nothing.
TEST(FuzzRegressions, NuscMapWithAFarNodeKeepsItsGroundTruth) {
  const std::string json = R"({"version": "1.3", "canvas_edge": [100, 100],
    "node": [{"token": "a", "x": -10, "y": 0}, {"token": "b", "x": 20, "y": 0},
             {"token": "c", "x": -5.2e42, "y": 0}, {"token": "d", "x": -5.2e42, "y": 1}],
    "line": [{"token": "near", "node_tokens": ["a", "b"]}, {"token": "far", "node_tokens": ["c", "d"]}],
    "polygon": [],
    "road_divider": [{"token": "r0", "line_token": "far"}],
    "lane_divider": [{"token": "r1", "line_token": "near"}],
    "ped_crossing": [], "road_segment": [], "lane": []})";
  const map::NuscMap m = map::NuscMap::parse(json, "far_node.json");
  // Patch centred at the origin, angle 0: x in [-15, 15], so the near line
  // (-10, 0) -> (20, 0) is cut at x = 15.
  const auto gt = m.extract_gt(0.0, 0.0, 0.0, map::MapGtOptions{});
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_EQ(gt[0].label, 0);
  ASSERT_EQ(gt[0].points.size(), 2u);
  EXPECT_DOUBLE_EQ(gt[0].points[0].x, -10.0);
  EXPECT_DOUBLE_EQ(gt[0].points[1].x, 15.0);
  EXPECT_TRUE(m.extract_gt(1e300, -1e300, 0.0, map::MapGtOptions{}).empty());
}

// dtcl_fuzz_nuscenes (ASan heap-use-after-free): when the streamed read of
// ego_pose.json failed after a row's token was read, the whole-file read that
// follows kept that token's view into the freed block and used it for a
// first row without a token. The error must name the file; under
// -DDTCL_SANITIZE_ADDRESS=ON the old code fails this test with the
// use-after-free.
TEST(FuzzRegressions, NuscenesEgoPoseRetryDropsTheStreamedToken) {
  const std::string fixture =
      test::fixtures_dir() + "/mmdetection3d/tests/data/lyft/v1.01-train/v1.01-train";
  DTCL_REQUIRE_FIXTURE(fixture);
  const std::string root = test::make_temp_dir("fuzz_nusc");
  const std::string dir = root + "/v1.0-fuzz";
  std::filesystem::create_directories(dir);
  for (const char* t : {"sensor", "calibrated_sensor", "log", "scene", "sample", "sample_data"})
    std::filesystem::copy_file(fixture + "/" + t + ".json", dir + "/" + t + ".json");
  const std::string ego =
      write_file(dir, "ego_pose.json",
                 R"([{"rotation": [1, 0, 0, 0], "translation": [0, 0, 0], "timestamp": 1},
          {"token": "e1", "rotation": [1, 0, 0, 0], "translation": [0, 0, 0], "timestamp": "late"}])");
  try {
    (void)nusc::NuScenesDb::load(root, "v1.0-fuzz");
    FAIL() << "expected dtcl::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), ego);
    EXPECT_NE(e.message().find("timestamp"), std::string::npos) << e.message();
  }
}

}  // namespace
}  // namespace dtcl::data
