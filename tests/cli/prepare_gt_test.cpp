// `dtcl prepare` and `dtcl gt` end to end on small synthetic worlds written
// by `dtcl synth`, nuScenes and Argoverse 2 alike: the GT file's MapTR
// format, prepare's summary, "up to date" on a second run, a stale and a
// partial cache refused until --force.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/io/atomic_file.h"
#include "run_dtcl.h"
#include "test_paths.h"

namespace {

using dtcl::test::run_dtcl;

// A synthetic world (2 scenes: train + val) of `format`; its config.yaml.
std::string synth_world(const std::string& format) {
  const std::string dir = dtcl::test::make_temp_dir("cli_prep_" + format);
  const auto r = run_dtcl("synth --out " + dir + " --format " + format +
                          " --scenes 2 --frames 3 --seed 0 --threads 2 --quiet --base-config " +
                          dtcl::test::source_dir() + "/configs/dtcl_tiny_synth.yaml");
  EXPECT_EQ(r.code, 0) << r.output;
  return dir + "/config.yaml";
}

bool has(const std::string& out, const std::string& s) { return out.find(s) != std::string::npos; }

void check_prepare_and_gt(const std::string& format, const std::string& cache_name) {
  const std::string cfg = synth_world(format);
  const std::string root = std::filesystem::path(cfg).parent_path().string();
  const std::string cache = root + "/.dtcl_cache/" + cache_name;

  auto r = run_dtcl("prepare " + cfg + " --split val");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "val: ")) << r.output;
  EXPECT_TRUE(has(r.output, " samples, ")) << r.output;
  EXPECT_TRUE(has(r.output, " divider, ")) << r.output;
  EXPECT_TRUE(has(r.output, " ped_crossing, ")) << r.output;
  EXPECT_TRUE(has(r.output, " boundary in ")) << r.output;
  EXPECT_TRUE(has(r.output, "→ " + cache + " (key ")) << r.output;
  EXPECT_TRUE(std::filesystem::exists(cache + "/manifest.json"));

  r = run_dtcl("prepare " + cfg + " --split val");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "val: cache up to date (" + cache + ", key ")) << r.output;

  // Another point count: another key; the old cache is refused, not reused.
  r = run_dtcl("prepare " + cfg + " --split val --set data.num_points=30");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(has(
      r.output,
      "error: " + cache + ": a cache for another configuration exists; pass --force to replace it"))
      << r.output;
  r = run_dtcl("gt " + cfg + " --split val --out " + root + "/gt30.json --set data.num_points=30");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(
      has(r.output, "error: " + cache + ": prepare cache was built for another configuration"))
      << r.output;

  std::filesystem::remove(cache + "/manifest.json");
  r = run_dtcl("prepare " + cfg + " --split val");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(has(
      r.output,
      "error: " + cache + ": a partial cache exists (interrupted?); pass --force to rebuild it"))
      << r.output;
  r = run_dtcl("prepare " + cfg + " --split val --force");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "→ " + cache)) << r.output;

  // gt through the (ready) cache: MapTR's annotation format.
  r = run_dtcl("gt " + cfg + " --split val --out " + root + "/gt.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "wrote " + root + "/gt.json: ")) << r.output;
  const auto j = nlohmann::json::parse(dtcl::io::read_file(root + "/gt.json"));
  ASSERT_TRUE(j.contains("GTs"));
  ASSERT_GT(j["GTs"].size(), 0u);
  size_t vectors = 0;
  for (const auto& s : j["GTs"]) {
    EXPECT_TRUE(s.at("sample_token").is_string());
    for (const auto& v : s.at("vectors")) {
      ++vectors;
      const auto& pts = v.at("pts");
      EXPECT_EQ(v.at("pts_num").get<size_t>(), pts.size());
      EXPECT_GE(pts.size(), 2u);
      EXPECT_EQ(pts[0].size(), 2u);
      const std::string cls = v.at("cls_name");
      const int type = v.at("type");
      EXPECT_EQ(cls, (std::array<const char*, 3>{"divider", "ped_crossing", "boundary"}[type]));
    }
  }
  EXPECT_GT(vectors, 0u);
}

TEST(CliPrepare, NuscenesReadyStalePartial) { check_prepare_and_gt("nuscenes", "nuscenes-val"); }

TEST(CliPrepare, Av2ReadyStalePartial) { check_prepare_and_gt("av2", "av2-val"); }

}  // namespace
