// The loader on the test world: shapes, matrices that follow the resize,
// depth, vector and raster targets, history, seeded shuffling, sharding,
// thread-count independence and bad files.
#include <gtest/gtest.h>

#include <ATen/ATen.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "data/lidar_sweep.h"
#include "data/loader/batch_prefetch.h"
#include "data/loader/collate.h"
#include "data/loader/data_loader.h"
#include "data/loader/load_batch.h"
#include "data/map/aux_seg_targets.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "nuscenes_world_test_util.h"
#include "test_paths.h"

namespace dtcl::data {
namespace {

struct World {
  std::string root;
  DataConfig cfg;
  explicit World(int frames) {
    root = test::make_temp_dir("loader");
    test::NuscWorld w;
    w.frames = frames;
    w.write(root);
    cfg = w.data_config(root);
    cfg.batch_size = 2;
  }
  std::shared_ptr<const Dataset> dataset() const {
    return std::make_shared<nusc::NuScenesDataset>(cfg, "train");
  }
};

LoaderOptions plain() {
  LoaderOptions o;
  o.batch_size = 2;
  o.shuffle = false;
  o.training = false;
  return o;
}

TEST(LoaderBatch, ShapesMatricesDepthAndTargets) {
  World w(3);
  w.cfg.depth = true;
  w.cfg.num_workers = 0;
  DataLoader loader(w.dataset(), w.cfg, plain());
  EXPECT_EQ(loader.batches_per_epoch(), 2);
  Batch b;
  ASSERT_TRUE(loader.next(b));
  // 160×90 × 0.5 = 80×45, padded to 96×64.
  EXPECT_EQ(b.current.images.sizes(), (at::IntArrayRef{2, 6, 3, 64, 96}));
  EXPECT_EQ(b.batch_size(), 2);
  EXPECT_EQ(b.current.tokens, (std::vector<std::string>{"sample0000", "sample0001"}));
  // Padding is zero; the image is the constant colour written by the world
  // (BGR 40, 90, 160 for camera 0 → R channel (160 - 123.675) / 58.395).
  EXPECT_EQ(b.current.images[0][0][0][50][90].item<float>(), 0.0f);
  EXPECT_NEAR(b.current.images[0][0][0][10][10].item<float>(), (160 - 123.675) / 58.395, 0.03);
  // Lidar point (0, 10.5, -0.3) → principal point scaled by 0.5: (40, 22.5).
  at::Tensor P = b.current.model2img[0][0];
  at::Tensor p = at::tensor({0.0f, 10.5f, -0.3f, 1.0f});
  at::Tensor q = at::matmul(P, p);
  EXPECT_NEAR(q[2].item<float>(), 10.0f, 1e-4);
  EXPECT_NEAR(q[0].item<float>() / q[2].item<float>(), 40.0f, 1e-4);
  EXPECT_NEAR(q[1].item<float>() / q[2].item<float>(), 22.5f, 1e-4);
  EXPECT_NEAR(b.current.intrinsics[0][0][0][0].item<float>(), 40.0f, 1e-5);
  EXPECT_NEAR(b.current.img_aug[0][0][1][1].item<float>(), 0.5f, 1e-7);
  // Depth: the 10 m return at pixel (40, 22.5 → row 22 or 23: z is the
  // float -0.3f); the 40 m return is beyond 35 m. CAM_BACK sees it at 9.5 m.
  EXPECT_EQ(b.current.depth.sizes(), (at::IntArrayRef{2, 6, 64, 96}));
  EXPECT_FLOAT_EQ(b.current.depth[0][0].slice(0, 22, 24).select(1, 40).sum().item<float>(), 10.0f);
  EXPECT_FLOAT_EQ(b.current.depth[0][3].slice(0, 22, 24).select(1, 40).sum().item<float>(), 9.5f);
  EXPECT_EQ(at::count_nonzero(b.current.depth[0][0]).item<int64_t>(), 1);
  // Vector GT: one divider at x = -2 from y = -30 to 30, 2 orderings + 17 pads.
  ASSERT_EQ(b.current.targets.labels.size(), 2u);
  EXPECT_EQ(b.current.targets.labels[0].sizes(), (at::IntArrayRef{1}));
  at::Tensor pts = b.current.targets.points[0];
  EXPECT_EQ(pts.sizes(), (at::IntArrayRef{1, 19, 20, 2}));
  EXPECT_NEAR(pts[0][0][0][0].item<float>(), -2.0f, 1e-4);
  EXPECT_NEAR(pts[0][0][0][1].item<float>(), -30.0f, 1e-4);
  EXPECT_NEAR(pts[0][0][19][1].item<float>(), 30.0f, 1e-4);
  EXPECT_NEAR(pts[0][1][0][1].item<float>(), 30.0f, 1e-4);  // reversed
  EXPECT_EQ(pts[0][2][0][0].item<float>(), -10000.0f);
  // Rasters: column int((-2 + 15) * 100 / 30) = 43 is on for every row.
  EXPECT_EQ(b.current.targets.semantic_mask.sizes(), (at::IntArrayRef{2, 200, 100}));
  EXPECT_EQ(b.current.targets.semantic_mask[0][100][43].item<int64_t>(), 1);
  EXPECT_EQ(b.current.targets.semantic_mask[0][100][60].item<int64_t>(), 0);
  EXPECT_EQ(b.current.targets.instance_masks[0].sizes(), (at::IntArrayRef{2, 200, 100}));
  // History: sample 1's previous frame is 5 m behind.
  ASSERT_EQ(b.history.size(), 1u);
  EXPECT_EQ(b.history[0].tokens, (std::vector<std::string>{"sample0000", "sample0000"}));
  EXPECT_EQ(b.history2current.sizes(), (at::IntArrayRef{2, 1, 4, 4}));
  EXPECT_NEAR(b.history2current[1][0][1][3].item<float>(), -5.0f, 1e-5);
  EXPECT_NEAR(b.history2current_se2[1][0][1][2].item<float>(), -5.0f, 1e-5);
  EXPECT_FALSE(b.history[0].depth.defined());
  // can_bus: current frame's [0:3] = ego motion since the previous frame.
  EXPECT_NEAR(b.current.can_bus[1][0].item<float>(), 5.0f, 1e-5);
  EXPECT_NEAR(b.current.can_bus[0][0].item<float>(), 0.0f, 1e-6);
  EXPECT_NEAR(b.current.can_bus[1][3].item<float>(), 1.0f, 1e-6);  // quaternion w
  ASSERT_TRUE(loader.next(b));
  EXPECT_EQ(b.batch_size(), 1);  // 3 samples, batch 2, no drop_last
  EXPECT_FALSE(loader.next(b));
}

// collate batches the first data.history_frames of each sample's history;
// the current frame's can_bus deltas still refer to the sample's previous
// frame, so its inputs are the same with or without the history batched.
TEST(LoaderBatch, HistoryFramesFollowTheConfigAndCanBusKeepsItsPrevious) {
  World w(3);
  w.cfg.rasters = false;
  const auto ds = w.dataset();
  const Sample s = ds->sample(2);
  ASSERT_EQ(s.history.size(), 1u);
  const Batch with = collate({s}, {2}, w.cfg, /*training=*/false, 0);
  DataConfig none = w.cfg;
  none.history_frames = 0;
  const Batch without = collate({s}, {2}, none, /*training=*/false, 0);
  EXPECT_EQ(with.history.size(), 1u);
  EXPECT_TRUE(without.history.empty());
  EXPECT_EQ(without.history2current_se2.size(1), 0);
  EXPECT_TRUE(at::equal(with.current.can_bus, without.current.can_bus));
  EXPECT_TRUE(at::equal(with.current.images, without.current.images));
  // The deltas are those to the previous frame: not all zero.
  EXPECT_GT(with.current.can_bus.narrow(1, 0, 3).abs().sum().item<double>(), 0.0);
}

TEST(LoaderBatch, OptionalTargetsAreOffWhenNotConfigured) {
  World w(2);
  w.cfg.rasters = false;
  w.cfg.history_frames = 0;
  w.cfg.num_workers = 1;
  DataLoader loader(w.dataset(), w.cfg, plain());
  Batch b;
  ASSERT_TRUE(loader.next(b));
  EXPECT_FALSE(b.current.depth.defined());
  EXPECT_FALSE(b.current.targets.semantic_mask.defined());
  EXPECT_TRUE(b.history.empty());
}

// MapTRv2's segmentation masks: the BEV canvas of the rasters, the
// perspective grid of the padded images / 32, each equal to drawing the
// sample's GT directly with the batch's own projection.
TEST(LoaderBatch, AuxSegMasksFollowTheGridsAndTheProjection) {
  World w(2);
  w.cfg.aux_seg.bev = w.cfg.aux_seg.pv = true;
  w.cfg.num_workers = 1;
  auto ds = w.dataset();
  DataLoader loader(ds, w.cfg, plain());
  Batch b;
  ASSERT_TRUE(loader.next(b));
  const auto& t = b.current.targets;
  ASSERT_EQ(t.bev_seg_mask.sizes(), (at::IntArrayRef{2, 3, w.cfg.bev_h, w.cfg.bev_w}));
  ASSERT_EQ(t.pv_seg_mask.sizes(), (at::IntArrayRef{2, 6, 3, 2, 3}));  // 64 x 96 / 32
  EXPECT_GT(t.bev_seg_mask.sum().item<int64_t>(), 0);
  const Sample s = ds->sample(0);
  map::BevSegSpec bs;
  bs.height = w.cfg.bev_h;
  bs.width = w.cfg.bev_w;
  bs.range = Range2d::from_pc_range(w.cfg.pc_range);
  const auto bev = map::bev_seg_mask(s.gt, bs);
  EXPECT_TRUE(
      std::equal(bev.begin(), bev.end(), t.bev_seg_mask[0].contiguous().data_ptr<uint8_t>()));
  map::PvSegSpec ps;
  ps.feat_h = 2;
  ps.feat_w = 3;
  for (int64_t n = 0; n < 6; ++n) {
    Eigen::Matrix4d P;
    const auto m = b.current.model2img[0][n].to(at::kDouble).contiguous();
    for (int i = 0; i < 16; ++i) P(i / 4, i % 4) = m.data_ptr<double>()[i];
    const auto pv = map::pv_seg_mask(s.gt, P, ps);
    const auto got = t.pv_seg_mask[0][n].contiguous();
    EXPECT_TRUE(std::equal(pv.begin(), pv.end(), got.data_ptr<uint8_t>())) << "camera " << n;
  }
  for (const auto& h : b.history) EXPECT_FALSE(h.targets.bev_seg_mask.defined());
}

std::vector<std::string> tokens_of(DataLoader& l) {
  std::vector<std::string> out;
  Batch b;
  while (l.next(b)) out.insert(out.end(), b.current.tokens.begin(), b.current.tokens.end());
  return out;
}

TEST(LoaderBatch, SeededShuffleShardingAndThreadIndependence) {
  World w(8);
  w.cfg.rasters = false;
  w.cfg.history_frames = 0;
  w.cfg.num_workers = 2;
  auto ds = w.dataset();
  LoaderOptions o = plain();
  o.shuffle = true;
  o.seed = 11;
  DataLoader a(ds, w.cfg, o), b(ds, w.cfg, o);
  const auto ta = tokens_of(a), tb = tokens_of(b);
  EXPECT_EQ(ta, tb);
  EXPECT_EQ(ta.size(), 8u);
  EXPECT_EQ(std::set<std::string>(ta.begin(), ta.end()).size(), 8u);
  a.start_epoch(1);
  EXPECT_NE(tokens_of(a), ta);
  // Two ranks: disjoint halves covering everything.
  LoaderOptions r0 = o, r1 = o;
  r0.world_size = r1.world_size = 2;
  r1.rank = 1;
  DataLoader s0(ds, w.cfg, r0), s1(ds, w.cfg, r1);
  auto t0 = tokens_of(s0), t1 = tokens_of(s1);
  EXPECT_EQ(t0.size(), 4u);
  EXPECT_EQ(t1.size(), 4u);
  std::set<std::string> all(t0.begin(), t0.end());
  all.insert(t1.begin(), t1.end());
  EXPECT_EQ(all.size(), 8u);
  // Photometric augmentation gives the same pixels with 0 or 2 decoding
  // threads (data.num_workers).
  LoaderOptions aug = plain();
  aug.training = true;
  aug.seed = 5;
  DataConfig serial = w.cfg;
  serial.num_workers = 0;
  DataLoader x(ds, serial, aug), y(ds, w.cfg, aug);
  Batch bx, by;
  ASSERT_TRUE(x.next(bx));
  ASSERT_TRUE(y.next(by));
  EXPECT_TRUE(at::equal(bx.current.images, by.current.images));
  DataLoader z(ds, w.cfg, plain());
  Batch bz;
  ASSERT_TRUE(z.next(bz));
  EXPECT_FALSE(at::equal(bx.current.images, bz.current.images));
}

TEST(LoaderBatch, MissingImageFailsOrIsSkipped) {
  World w(3);
  w.cfg.rasters = false;
  std::filesystem::remove(w.root + "/samples/CAM_BACK/CAM_BACK0001.jpg");
  DataLoader strict(w.dataset(), w.cfg, plain());
  Batch b;
  DTCL_EXPECT_THROW_WITH(strict.next(b),
                         w.root +
                             "/samples/CAM_BACK/CAM_BACK0001.jpg: image file not found (set "
                             "data.skip_bad_samples: true to skip such samples)");
  w.cfg.skip_bad_samples = true;
  auto ds = w.dataset();  // skips sample 1 when building the split
  EXPECT_EQ(ds->size(), 2u);
  // Sample 2 survives the split check but its history frame is sample 1,
  // whose image is missing: the loader drops it too and counts it.
  DataLoader lenient(ds, w.cfg, plain());
  EXPECT_EQ(tokens_of(lenient), (std::vector<std::string>{"sample0000"}));
  EXPECT_EQ(lenient.skipped(), 1);
  w.cfg.history_frames = 0;
  DataLoader no_hist(w.dataset(), w.cfg, plain());
  EXPECT_EQ(tokens_of(no_hist), (std::vector<std::string>{"sample0000", "sample0002"}));
}

// Training's policy (replace) and the standalone loader's (drop) come from
// one function; without data.skip_bad_samples the error names the file and
// the key.
TEST(LoaderBatch, LoadBatchReplacesOrDropsABadSample) {
  World w(3);
  w.cfg.rasters = false;
  std::filesystem::remove(w.root + "/samples/CAM_BACK/CAM_BACK0001.jpg");
  w.cfg.skip_bad_samples = true;
  const auto ds = w.dataset();  // samples 0 and 2; 2's history frame is the damaged 1
  ASSERT_EQ(ds->size(), 2u);
  LoadOptions lo;
  lo.training = false;
  const LoadedBatch replaced = load_batch(*ds, {1, 0}, w.cfg, lo);
  EXPECT_EQ(replaced.batch.current.tokens, (std::vector<std::string>{"sample0000", "sample0000"}));
  EXPECT_EQ(replaced.skipped, 1);
  lo.skip_action = SkipAction::kDrop;
  const LoadedBatch dropped = load_batch(*ds, {1, 0}, w.cfg, lo);
  EXPECT_EQ(dropped.batch.current.tokens, (std::vector<std::string>{"sample0000"}));
  EXPECT_EQ(dropped.skipped, 1);
  const LoadedBatch none = load_batch(*ds, {1}, w.cfg, lo);
  EXPECT_EQ(none.batch.batch_size(), 0);
  EXPECT_EQ(none.skipped, 1);
  DataConfig strict = w.cfg;
  strict.skip_bad_samples = false;
  DTCL_EXPECT_THROW_WITH(load_batch(*ds, {0, 1}, strict, lo),
                         w.root +
                             "/samples/CAM_BACK/CAM_BACK0001.jpg: image file not found (set "
                             "data.skip_bad_samples: true to skip such samples)");
}

// A reader whose sample `empty` has no GT (a frame with no map element in
// range), the rest as the wrapped one.
class WithoutGtAt : public Dataset {
 public:
  WithoutGtAt(std::shared_ptr<const Dataset> ds, size_t empty)
      : ds_(std::move(ds)), empty_(empty) {}
  std::string name() const override { return ds_->name(); }
  size_t size() const override { return ds_->size(); }
  Sample sample(size_t i) const override {
    Sample s = ds_->sample(i);
    if (i == empty_) s.gt.clear();
    return s;
  }
  const std::vector<std::string>& class_names() const override { return ds_->class_names(); }
  std::vector<double> range() const override { return ds_->range(); }
  std::string sample_token(size_t i) const override { return ds_->sample_token(i); }

 private:
  std::shared_ptr<const Dataset> ds_;
  size_t empty_;
};

// MapTR's filter_empty_gt: training replaces a sample without GT by the
// next one that has some (data.filter_empty_gt, what MapTask asks for).
TEST(LoaderBatch, SamplesWithoutGtAreReplacedWhenAsked) {
  World w(4);
  w.cfg.rasters = false;
  const WithoutGtAt ds(w.dataset(), 0);
  ASSERT_GE(ds.size(), 2u);
  LoadOptions lo;
  lo.training = false;
  lo.skip_empty_gt = true;
  const LoadedBatch b = load_batch(ds, {0}, w.cfg, lo);
  EXPECT_EQ(b.batch.current.tokens, (std::vector<std::string>{ds.sample_token(1)}));
  EXPECT_EQ(b.skipped, 1);
  lo.skip_empty_gt = false;
  const LoadedBatch kept = load_batch(ds, {0}, w.cfg, lo);
  EXPECT_EQ(kept.batch.current.tokens, (std::vector<std::string>{ds.sample_token(0)}));
  EXPECT_EQ(kept.batch.current.targets.labels[0].size(0), 0);
}

// The sweep is read in the format the reader recorded, not guessed from the
// file name; a frame without one is an error naming it.
TEST(LoaderBatch, LidarSweepFollowsTheRecordedFormat) {
  World w(1);
  const auto ds = w.dataset();
  Sample s = ds->sample(0);
  EXPECT_EQ(s.current.lidar_format, LidarFormat::kNuscPcdBin);
  EXPECT_FALSE(read_lidar_sweep(s.current).empty());
  s.current.lidar_format = LidarFormat::kAv2Feather;  // a .pcd.bin is not a feather file
  EXPECT_THROW(read_lidar_sweep(s.current), Error);
  s.current.lidar_format = LidarFormat::kNone;
  const std::string no_sweep =
      "sample0000: the frame has no LiDAR sweep, which data.depth needs (set data.depth: false, "
      "or use a dataset with LIDAR_TOP / lidar sweeps)";
  DTCL_EXPECT_THROW_WITH(read_lidar_sweep(s.current), no_sweep);
  DataConfig depth = w.cfg;
  depth.depth = true;
  DTCL_EXPECT_THROW_WITH(collate({s}, {0}, depth, /*training=*/false, 0), no_sweep);
}

// Both modes of BatchPrefetch give the batch of the key asked for: the
// prefetched one when it matches (built once), else one built in line; a
// failed background build is rethrown by get().
TEST(LoaderBatch, BatchPrefetchInBackgroundOrInLine) {
  for (const bool background : {true, false}) {
    std::atomic<int> builds{0};
    BatchPrefetch<int> ahead(
        [&](const int& k) {
          ++builds;
          DTCL_CHECK(k >= 0, ErrorKind::kData, "batch " + std::to_string(k), "negative key");
          Batch b;
          b.current.tokens = {std::to_string(k)};
          return b;
        },
        background);
    ahead.prefetch(1);
    EXPECT_EQ(ahead.get(1).current.tokens, std::vector<std::string>{"1"}) << background;
    EXPECT_EQ(builds.load(), 1) << background;
    ahead.prefetch(2);
    EXPECT_EQ(ahead.get(3).current.tokens, std::vector<std::string>{"3"}) << background;
    EXPECT_EQ(builds.load(), background ? 3 : 2) << background;  // 2 was built in vain
    ahead.prefetch(-1);
    DTCL_EXPECT_THROW_WITH(ahead.get(-1), "batch -1: negative key");
  }
}

}  // namespace
}  // namespace dtcl::data
