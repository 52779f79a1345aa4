// The prepare cache for Argoverse 2 (a synthetic AV2 world): the same
// cache, key and refusal rules as nuScenes through data::make_dataset, with
// AV2's own settings in the key.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/config/schema.h"
#include "core/error.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "data/gt_export.h"
#include "data/prepare_cache.h"
#include "synth_test_options.h"
#include "test_paths.h"

namespace dtcl::data {
namespace {

DataConfig av2_world() {
  static const std::string root = [] {
    synth::SynthOptions o = test::synth_test_options("av2_prep", 2, 3, 5);
    o.format = synth::OutputFormat::kAv2;
    synth::generate_dataset(o);
    return o.out;
  }();
  DataConfig cfg = config::load_section<DataConfig>(root + "/config.yaml", "data");
  cfg.cache_dir = test::make_temp_dir("av2_prep_cache");
  return cfg;
}

TEST(Av2Prepare, KeyCoversTheAv2Settings) {
  const DataConfig cfg = av2_world();
  ASSERT_EQ(cfg.dataset, DatasetKind::kArgoverse2);
  const PrepareCache base(cfg, cfg.val_split);
  EXPECT_EQ(base.dir(), cfg.cache_dir + "/av2-" + cfg.val_split);
  auto key_with = [&](auto&& change) {
    DataConfig c = cfg;
    change(c);
    return PrepareCache(c, c.val_split).key();
  };
  EXPECT_EQ(key_with([](DataConfig&) {}), base.key());
  EXPECT_EQ(key_with([](DataConfig& c) { c.av2.image_pad_size = 1024; }),
            base.key());  // pixels only
  EXPECT_EQ(key_with([](DataConfig& c) { c.av2.train_interval = 3; }),
            base.key());  // not this split's
  EXPECT_NE(key_with([](DataConfig& c) { c.av2.val_interval = 2; }), base.key());
  EXPECT_NE(key_with([](DataConfig& c) { c.av2.gt_rules = "maptr"; }), base.key());
  EXPECT_NE(key_with([](DataConfig& c) { c.av2.sync_tolerance_ms = 5.0; }), base.key());
  EXPECT_NE(key_with([](DataConfig& c) { c.av2.exclude_failed_logs = false; }), base.key());
  EXPECT_NE(key_with([](DataConfig& c) { c.num_points = 30; }), base.key());
}

TEST(Av2Prepare, CacheSuppliesTheGtAndIsRefusedWhenStale) {
  DataConfig cfg = av2_world();
  cfg.av2.val_interval = 1;
  const std::string split = cfg.val_split;
  const auto fresh = make_dataset(cfg, split);
  EXPECT_FALSE(fresh->cached());  // no cache yet: computed on the fly
  ASSERT_EQ(fresh->size(), 3u);
  const auto gts = collect_gt(*fresh, 2, nullptr);
  PrepareCache cache(cfg, split);
  cache.write(gts);
  ASSERT_EQ(cache.status(), PrepareCache::Status::kReady);

  const auto cached = make_dataset(cfg, split);
  EXPECT_TRUE(cached->cached());
  EXPECT_FALSE(make_dataset(cfg, split, /*use_cache=*/false)->cached());
  for (size_t i = 0; i < cached->size(); ++i) {
    EXPECT_EQ(cached->sample_token(i), gts[i].token);
    const Sample s = cached->sample(i);
    const Sample f = fresh->sample(i);
    ASSERT_EQ(s.gt.size(), f.gt.size()) << i;
    for (size_t g = 0; g < s.gt.size(); ++g) {
      EXPECT_EQ(s.gt[g].label, f.gt[g].label);
      ASSERT_EQ(s.gt[g].points.size(), f.gt[g].points.size());
      for (size_t p = 0; p < s.gt[g].points.size(); ++p)
        EXPECT_NEAR(s.gt[g].points[p].x, f.gt[g].points[p].x, 1e-9);
    }
  }
  ASSERT_GT(gts[0].gt.size(), 0u);  // the comparison above compared something

  DataConfig other = cfg;
  other.av2.gt_rules = "maptr";
  DTCL_EXPECT_THROW_CONTAINS(make_dataset(other, split),
                             cache.dir() + ": prepare cache was built for another configuration");
  std::filesystem::remove(cache.dir() + "/manifest.json");
  DTCL_EXPECT_THROW_CONTAINS(make_dataset(cfg, split), cache.dir() + ": prepare cache is partial");
}

}  // namespace
}  // namespace dtcl::data
