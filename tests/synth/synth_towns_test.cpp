// The synthetic world's towns (synth/towns.h): separate road networks and
// map locations, and the geographic split that puts whole towns in val, read
// back through the nuScenes and Argoverse 2 readers with data.split_scheme:
// geographic.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/config/schema.h"
#include "core/io/atomic_file.h"
#include "data/av2/av2_dataset.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "data/nuscenes/nuscenes_db.h"
#include "synth/synth_dataset.h"
#include "synth/towns.h"
#include "synth_test_options.h"
#include "test_paths.h"

namespace dtcl::synth {
namespace {

namespace fs = std::filesystem;

TEST(SynthTowns, GeographicSplitPutsWholeTownsInVal) {
  // 12 scenes over 3 towns: scene s in town s mod 3; the last town is val.
  const SceneSplit g = geographic_split(12, 3);
  EXPECT_EQ(g.val, (std::vector<int>{2, 5, 8, 11}));
  EXPECT_EQ(g.train, (std::vector<int>{0, 1, 3, 4, 6, 7, 9, 10}));
  // 10 towns: towns 5 and 10 (indices 4, 9) are val, as val_scene_indices picks.
  const SceneSplit ten = geographic_split(23, 10);
  EXPECT_EQ(ten.val, (std::vector<int>{4, 9, 14, 19}));
  EXPECT_EQ(ten.train.size() + ten.val.size(), 23u);
  EXPECT_EQ(scenes_in_town(0, 23, 10), 3);
  EXPECT_EQ(scenes_in_town(3, 23, 10), 2);
  DTCL_EXPECT_THROW_WITH(geographic_split(3, 4),
                         "--towns: a geographic split needs 2 to 3 towns (one scene each at "
                         "least), got 4");
}

TEST(SynthTowns, TownsHaveTheirOwnRoadsAndLocations) {
  const World one = build_town(5, 0, 1, 8);
  EXPECT_EQ(one.location, "synth-town");
  // The one-town world is the world of a plain build (the default world).
  const World plain = build_world(5, world_nodes_for(8));
  EXPECT_EQ(one.xs, plain.xs);
  EXPECT_EQ(one.ys, plain.ys);
  const World a = build_town(5, 0, 2, 8), b = build_town(5, 1, 2, 8);
  EXPECT_EQ(a.location, "synth-town-1");
  EXPECT_EQ(b.location, "synth-town-2");
  EXPECT_NE(a.xs, b.xs);  // another road network
  EXPECT_NE(town_seed(5, 0, 2), town_seed(5, 1, 2));
}

TEST(SynthTowns, GeographicSplitReadsBackWithoutSharedTowns) {
  SynthOptions o = test::synth_test_options("synth_towns", 6, 2, 3);
  o.towns = 3;
  const SynthStats st = generate_dataset(o);
  EXPECT_EQ(st.towns, 3);
  EXPECT_EQ(st.geographic_train_scenes, 4);
  EXPECT_EQ(st.geographic_val_scenes, 2);
  EXPECT_EQ(st.train_scenes, 5);  // the original split: every fifth scene in val
  const std::string root = fs::absolute(o.out).lexically_normal().string();
  const auto splits = nlohmann::json::parse(io::read_file(root + "/splits.json"));
  EXPECT_EQ(splits["geographic"]["val"], nlohmann::json::array({"scene-0003", "scene-0006"}));
  EXPECT_EQ(splits["val"], nlohmann::json::array({"scene-0005"}));
  const auto map_rows = nlohmann::json::parse(io::read_file(root + "/v1.0-mini/map.json"));
  ASSERT_EQ(map_rows.size(), 3u);
  for (const auto& m : map_rows) EXPECT_EQ(m["log_tokens"].size(), 2u);
  for (int t = 1; t <= 3; ++t) {
    EXPECT_TRUE(fs::exists(root + "/maps/expansion/synth-town-" + std::to_string(t) + ".json"));
  }
  EXPECT_NE(io::read_file(root + "/config.yaml").find("split_scheme=geographic"),
            std::string::npos);

  // Through the reader: the geographic scheme's splits share no town, the
  // original one's do.
  data::DataConfig cfg;
  cfg.root = root;
  cfg.version = "v1.0-mini";
  cfg.splits_file = root + "/splits.json";
  const auto locations = [&](const std::string& split) {
    std::set<std::string> out;
    const data::nusc::NuScenesDataset ds(cfg, split);
    for (size_t i = 0; i < ds.size(); ++i) out.insert(ds.sample(i).current.location);
    return out;
  };
  const std::set<std::string> orig_train = locations("train"), orig_val = locations("val");
  EXPECT_EQ(orig_val, (std::set<std::string>{"synth-town-2"}));  // scene-0005: town 5 mod 3
  EXPECT_TRUE(orig_train.count("synth-town-2"));
  cfg.split_scheme = data::SplitScheme::kGeographic;
  const data::nusc::NuScenesDataset geo_val(cfg, "val");
  EXPECT_EQ(geo_val.size(), 4u);  // 2 scenes x 2 key frames
  EXPECT_EQ(geo_val.name(), "nuscenes:v1.0-mini:val:geographic");
  const std::set<std::string> train = locations("train"), val = locations("val");
  EXPECT_EQ(train, (std::set<std::string>{"synth-town-1", "synth-town-2"}));
  EXPECT_EQ(val, (std::set<std::string>{"synth-town-3"}));
  // Every frame's GT comes from its own town's map.
  EXPECT_FALSE(geo_val.sample(0).gt.empty());
}

TEST(SynthTowns, BadTownCountsAreUsageErrors) {
  SynthOptions o = test::synth_test_options("synth_towns_bad", 2, 2, 0);
  o.towns = 3;
  DTCL_EXPECT_THROW_WITH(generate_dataset(o),
                         "--towns: must be in [1, --scenes = 2] (every town has a scene), got 3");
}

// The Argoverse 2 layout of a world of towns: logs in the official split
// directories, and splits.json's "geographic" object of log ids read back by
// Av2Dataset under data.split_scheme geographic.
TEST(SynthTowns, Av2GeographicSplitReadsBackAcrossTheSplitDirectories) {
  SynthOptions o = test::synth_test_options("synth_towns_av2", 6, 2, 4);
  o.towns = 3;
  o.format = OutputFormat::kAv2;
  const SynthStats st = generate_dataset(o);
  EXPECT_EQ(st.towns, 3);
  EXPECT_EQ(st.geographic_train_scenes, 4);
  EXPECT_EQ(st.geographic_val_scenes, 2);
  const std::string root = fs::absolute(o.out).lexically_normal().string();
  const auto splits = nlohmann::json::parse(io::read_file(root + "/splits.json"));
  // Scenes 2 and 5 (0-based) are town 3's (s mod 3), both in the train
  // directory; the original val log (scene 4, town 2) is geographic train.
  const auto geo_val = splits["geographic"]["val"].get<std::vector<std::string>>();
  ASSERT_EQ(geo_val.size(), 2u);
  for (const std::string& id : geo_val) EXPECT_TRUE(fs::is_directory(root + "/sensor/train/" + id));
  ASSERT_EQ(splits["val"].size(), 1u);
  const std::string orig_val = splits["val"][0];
  EXPECT_TRUE(fs::is_directory(root + "/sensor/val/" + orig_val));
  const auto geo_train = splits["geographic"]["train"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(geo_train.begin(), geo_train.end(), orig_val), geo_train.end());
  EXPECT_NE(io::read_file(root + "/config.yaml").find("split_scheme=geographic"),
            std::string::npos);

  data::DataConfig cfg = config::load_section<data::DataConfig>(root + "/config.yaml", "data");
  EXPECT_EQ(cfg.splits_file, root + "/splits.json");
  const auto log_ids = [&](const std::string& split) {
    std::vector<std::string> ids;
    for (const std::string& d : data::av2::split_log_dirs(cfg, split))
      ids.push_back(fs::path(d).filename().string());
    return ids;
  };
  // The original scheme: the split directories' logs.
  EXPECT_EQ(log_ids("val"), splits["val"].get<std::vector<std::string>>());
  cfg.split_scheme = data::SplitScheme::kGeographic;
  std::vector<std::string> want_val = geo_val;
  std::sort(want_val.begin(), want_val.end());
  EXPECT_EQ(log_ids("val"), want_val);
  const std::vector<std::string> train_ids = log_ids("train");
  EXPECT_EQ(train_ids.size(), 4u);  // the val directory's log among them
  EXPECT_NE(std::find(train_ids.begin(), train_ids.end(), orig_val), train_ids.end());
  const data::av2::Av2Dataset val(cfg, "val");
  EXPECT_EQ(val.name(), "av2:val:geographic");
  EXPECT_EQ(val.size(), 2u);  // sweep 0 of each log (val_interval 4)
  EXPECT_FALSE(val.sample(0).gt.empty());
}

}  // namespace
}  // namespace dtcl::synth
