// The standalone data loader: a split's samples in seeded, sharded order →
// data::Batch tensors (data/batch.h documents every field's dtype, shape
// and frame). Training builds its batches through train::MapTask on the
// indices the trainer chooses; both build a batch with data::load_batch
// (bad samples, data/loader/load_batch.h) one batch ahead through
// data::BatchPrefetch, and decode its images on data.num_workers threads
// (data/loader/collate.h). This loader serves benchmarks, tests and tools.
//
//   auto ds = std::shared_ptr<const data::Dataset>(data::make_dataset(cfg.data, "train"));
//   data::LoaderOptions lo = data::LoaderOptions::from_config(cfg.data, /*training=*/true);
//   lo.seed = cfg.seed;  lo.rank = rank;  lo.world_size = world;
//   data::DataLoader loader(ds, cfg.data, lo);
//   for (int64_t epoch = 0; epoch < epochs; ++epoch) {
//     loader.start_epoch(epoch);                 // seeded shuffle, this rank's shard
//     data::Batch b;
//     while (loader.next(b)) { ... b.current.images: float32 [B, N, 3, H, W] ... }
//   }
//
// Determinism: the sample order depends on (seed, epoch) only; per-sample
// randomness is collate's (seeded by seed, epoch and sample index), so a
// run is reproducible whatever the thread count. Sharding follows torch's
// DistributedSampler: the shuffled index list is padded by wrapping to a
// multiple of world_size and rank r takes positions r, r + world_size, ...
// Errors: a dtcl::Error of a batch build is rethrown by next(); with
// data.skip_bad_samples the sample is dropped from its batch instead and
// counted (skipped()).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "data/batch.h"
#include "data/data_config.h"
#include "data/dataset.h"
#include "data/loader/batch_prefetch.h"

namespace dtcl::data {

struct LoaderOptions {
  int batch_size = 1;
  bool shuffle = true;
  bool drop_last = false;
  uint64_t seed = 0;
  int rank = 0;
  int world_size = 1;
  bool training = true;        ///< photometric augmentation (if data.photometric_aug)
  bool skip_empty_gt = false;  ///< MapTR's filter_empty_gt (training)

  /// batch_size from the config; shuffle and skip_empty_gt follow
  /// `training`. The decoding threads are the config's data.num_workers.
  static LoaderOptions from_config(const DataConfig& cfg, bool training);
};

class DataLoader {
 public:
  DataLoader(std::shared_ptr<const Dataset> dataset, const DataConfig& cfg, LoaderOptions opt);
  DataLoader(const DataLoader&) = delete;
  DataLoader& operator=(const DataLoader&) = delete;

  /// Starts (or restarts) an epoch: reshuffles with (seed, epoch) and
  /// starts building its first batch.
  void start_epoch(int64_t epoch);
  /// The next batch of this rank's shard; false when the epoch is done.
  bool next(Batch& out);
  /// Batches per epoch on this rank.
  int64_t batches_per_epoch() const { return num_batches_; }
  /// Dataset indices of this rank's shard for `epoch`, in batch order.
  std::vector<size_t> shard_indices(int64_t epoch) const;
  /// Samples dropped (skip_bad_samples / skip_empty_gt) so far.
  int64_t skipped() const { return skipped_.load(); }

 private:
  using Key = std::pair<int64_t, int64_t>;  ///< (epoch, batch index)
  Batch build(const Key& key);

  std::shared_ptr<const Dataset> ds_;
  DataConfig cfg_;
  LoaderOptions opt_;
  int64_t epoch_ = 0;
  std::vector<size_t> order_;
  uint64_t epoch_seed_ = 0;
  int64_t num_batches_ = 0;
  int64_t next_out_ = 0;
  std::atomic<int64_t> skipped_{0};
  /// Declared last: a build in flight ends before the members it reads go.
  BatchPrefetch<Key> ahead_;
};

}  // namespace dtcl::data
