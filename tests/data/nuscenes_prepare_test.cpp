// The prepare cache (key, stale / partial refusal, reuse) and the MapTR
// annotation export.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/dataset_factory.h"
#include "data/gt_export.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "data/prepare_cache.h"
#include "nuscenes_world_test_util.h"
#include "test_paths.h"

namespace dtcl::data {
namespace {

struct World {
  std::string root;
  DataConfig cfg;
  World() {
    root = test::make_temp_dir("nusc_prep");
    test::NuscWorld w;
    w.write_images = false;
    w.write(root);
    cfg = w.data_config(root);
    cfg.cache_dir = root + "/cache";
    cfg.cameras = nusc::default_cameras();
  }
};

TEST(NuscenesPrepare, AnnotationJsonInMapTrFormat) {
  World w;
  nusc::NuScenesDataset ds(w.cfg, "val");
  const auto gts = collect_gt(ds, 2, nullptr);
  ASSERT_EQ(gts.size(), 3u);
  EXPECT_EQ(gts[1].token, "sample0001");
  const auto j = nlohmann::json::parse(gt_annotations_json(gts, ds.class_names()));
  ASSERT_EQ(j.at("GTs").size(), 3u);
  const auto& v = j["GTs"][0]["vectors"][0];
  EXPECT_EQ(j["GTs"][0]["sample_token"], "sample0000");
  EXPECT_EQ(v["cls_name"], "divider");
  EXPECT_EQ(v["type"], 0);
  EXPECT_EQ(v["pts_num"], 2);
  EXPECT_NEAR(v["pts"][0][0].get<double>(), -2.0, 1e-6);
  EXPECT_NEAR(v["pts"][1][1].get<double>(), 30.0, 1e-6);
  EXPECT_EQ(count_per_class(gts, 3), (std::vector<int64_t>{3, 0, 0}));
}

TEST(NuscenesPrepare, CacheIsReusedOnlyWhenItsKeyMatches) {
  World w;
  PrepareCache cache(w.cfg, "train");
  EXPECT_EQ(cache.status(), PrepareCache::Status::kMissing);
  {
    nusc::NuScenesDataset ds(w.cfg, "train");
    cache.write(collect_gt(ds, 1, nullptr));
  }
  EXPECT_EQ(cache.status(), PrepareCache::Status::kReady);
  // With the cache the map is not needed any more.
  std::filesystem::remove(w.root + "/maps/expansion/test-town.json");
  EXPECT_FALSE(make_dataset(w.cfg, "train", /*use_cache=*/false)->cached());
  const auto cached = make_dataset(w.cfg, "train");
  EXPECT_TRUE(cached->cached());
  Sample s = cached->sample(1);
  ASSERT_EQ(s.gt.size(), 1u);
  EXPECT_NEAR(s.gt[0].points[0].x, -2.0, 1e-6);
  // Another point count → another key → refused, never silently reused.
  DataConfig other = w.cfg;
  other.num_points = 30;
  PrepareCache stale(other, "train");
  EXPECT_NE(stale.key(), cache.key());
  EXPECT_EQ(stale.status(), PrepareCache::Status::kStale);
  DTCL_EXPECT_THROW_WITH(make_dataset(other, "train"),
                         cache.dir() + ": prepare cache was built for another configuration (key " +
                             cache.key() + ", expected " + stale.key() +
                             "); rerun `dtcl prepare CONFIG --force`");
  // A missing manifest = partial.
  std::filesystem::remove(cache.dir() + "/manifest.json");
  EXPECT_EQ(cache.status(), PrepareCache::Status::kPartial);
  DTCL_EXPECT_THROW_WITH(cache.read(),
                         cache.dir() +
                             ": prepare cache is partial (interrupted?); rerun `dtcl prepare "
                             "CONFIG --force`");
}

}  // namespace
}  // namespace dtcl::data
