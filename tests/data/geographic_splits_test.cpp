// StreamMapNet's geographic nuScenes split (data.split_scheme: geographic):
// the built-in table against its data file, the counts its source gives,
// the reader selecting by it, and the config rules.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "core/config/schema.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/data_config.h"
#include "data/nuscenes/geographic_splits.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "data/nuscenes/official_splits.h"
#include "nuscenes_world_test_util.h"
#include "test_paths.h"

namespace dtcl::data::nusc {
namespace {

std::vector<std::string> names_of(const std::vector<int>& nums) {
  std::vector<std::string> out;
  for (int n : nums) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "scene-%04d", n);
    out.emplace_back(buf);
  }
  return out;
}

TEST(GeographicSplits, BuiltInTableEqualsTheDataFile) {
  std::ifstream f(test::source_dir() + "/data/splits/nuscenes_geographic.json");
  ASSERT_TRUE(f.good());
  const nlohmann::json j = nlohmann::json::parse(f);
  const auto& t = geographic_split_numbers();
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(names_of(t.at("train")), j.at("train").get<std::vector<std::string>>());
  EXPECT_EQ(names_of(t.at("val")), j.at("val").get<std::vector<std::string>>());
}

TEST(GeographicSplits, CountsAndCoverageMatchTheSource) {
  // data/splits/README.md: 698 train, 148 val, disjoint, all trainval
  // scenes but four.
  const auto& t = geographic_split_numbers();
  const std::set<int> train(t.at("train").begin(), t.at("train").end());
  const std::set<int> val(t.at("val").begin(), t.at("val").end());
  EXPECT_EQ(train.size(), 698u);
  EXPECT_EQ(val.size(), 148u);
  EXPECT_EQ(t.at("train").size(), 698u);  // no repeats
  for (int v : val) EXPECT_FALSE(train.count(v)) << v;
  std::set<int> trainval;
  for (const char* s : {"train", "val"})
    for (int n : official_split_numbers().at(s)) trainval.insert(n);
  std::vector<int> missing;
  for (int n : trainval)
    if (!train.count(n) && !val.count(n)) missing.push_back(n);
  EXPECT_EQ(missing, (std::vector<int>{410, 641, 805, 910}));
  for (int n : train) EXPECT_TRUE(trainval.count(n)) << n;
  for (int n : val) EXPECT_TRUE(trainval.count(n)) << n;
  // The two schemes differ: most geographic val scenes are official train.
  int official_train = 0;
  const auto& off = official_split_numbers().at("train");
  for (int n : val) official_train += static_cast<int>(std::count(off.begin(), off.end(), n));
  EXPECT_EQ(official_train, 116);
}

TEST(GeographicSplits, SplitScenesSelectsByScheme) {
  EXPECT_EQ(split_scenes("", "val", "v1.0-trainval", SplitScheme::kGeographic).size(), 148u);
  EXPECT_EQ(split_scenes("", "train", "v1.0-mini", SplitScheme::kGeographic).size(), 698u);
  EXPECT_EQ(split_scenes("", "val", "v1.0-trainval", SplitScheme::kGeographic).front(),
            "scene-0001");
  EXPECT_EQ(split_scenes("", "val", "v1.0-trainval").size(), 150u);
  DTCL_EXPECT_THROW_WITH(split_scenes("", "test", "v1.0-test", SplitScheme::kGeographic),
                         "data.split_scheme: the geographic scheme has splits train and val, not "
                         "'test'");
}

TEST(GeographicSplits, ReaderBuildsTheListedScenes) {
  // The test world's one scene, scene-0061, is a geographic train scene.
  const std::string root = test::make_temp_dir("nusc_geo");
  test::NuscWorld w;
  w.frames = 3;
  w.write_images = false;
  w.write(root);
  DataConfig cfg = w.data_config(root);
  cfg.splits_file.clear();
  cfg.split_scheme = SplitScheme::kGeographic;
  NuScenesDataset ds(cfg, "train");
  EXPECT_EQ(ds.size(), 3u);
  EXPECT_EQ(ds.name(), "nuscenes:v1.0-mini:train:geographic");
}

TEST(GeographicSplits, ASplitsFileGivesItsGeographicObject) {
  const std::string dir = test::make_temp_dir("geo_splits_file");
  const std::string with = dir + "/with.json", without = dir + "/without.json";
  io::write_file_atomic(with,
                        R"({"train": ["scene-0001", "scene-0002"], "val": ["scene-0003"],)"
                        R"( "geographic": {"train": ["scene-0002"], "val": ["scene-0001"]}})");
  io::write_file_atomic(without, R"({"train": ["scene-0001"], "val": ["scene-0003"]})");
  EXPECT_EQ(split_scenes(with, "train", "v1.0-mini"),
            (std::vector<std::string>{"scene-0001", "scene-0002"}));
  EXPECT_EQ(split_scenes(with, "train", "v1.0-mini", SplitScheme::kGeographic),
            (std::vector<std::string>{"scene-0002"}));
  EXPECT_EQ(split_scenes(with, "val", "v1.0-mini", SplitScheme::kGeographic),
            (std::vector<std::string>{"scene-0001"}));
  DTCL_EXPECT_THROW_WITH(split_scenes(with, "test", "v1.0-mini", SplitScheme::kGeographic),
                         with + ": no split named 'geographic.test'");
  DTCL_EXPECT_THROW_WITH(
      split_scenes(without, "val", "v1.0-mini", SplitScheme::kGeographic),
      without +
          ": data.split_scheme geographic reads the splits file's \"geographic\" object "
          "{split: [names]}, which this file has not (a synthetic world writes one with "
          "dtcl synth --towns N, N >= 2; for Argoverse 2, tools/av2_split_lists.py converts "
          "StreamMapNet's log lists)");
}

TEST(GeographicSplits, ConfigRules) {
  DataConfig c;
  c.split_scheme = SplitScheme::kGeographic;
  c.validate(config::Key("data"));  // nuScenes, built-in lists: fine
  c.splits_file = "s.json";
  c.validate(config::Key("data"));  // the file's "geographic" object (a synthetic world)
  c.splits_file.clear();
  c.dataset = DatasetKind::kArgoverse2;
  DTCL_EXPECT_THROW_WITH(c.validate(config::Key("data")),
                         "data.split_scheme: geographic on av2 reads data.splits_file's "
                         "\"geographic\" object: StreamMapNet's Argoverse 2 log lists "
                         "(av2_train_split.txt / av2_val_split.txt) are not shipped; convert "
                         "them with tools/av2_split_lists.py TRAIN_TXT VAL_TXT --out FILE and "
                         "set data.splits_file: FILE (data/splits/README.md)");
  c.splits_file = "av2_geographic.json";
  c.validate(config::Key("data"));  // the lists from a splits file
}

}  // namespace
}  // namespace dtcl::data::nusc
