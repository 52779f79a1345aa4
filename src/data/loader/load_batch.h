// Samples of a dataset → one Batch, surviving damaged files: the one place
// that decides what happens to a sample that does not load. Without
// data.skip_bad_samples a dtcl::Error while loading or collating stops the
// caller, naming the file and the key that would skip it. With it, a bad
// sample is replaced by the next index that loads (training: the batch keeps
// its size) or dropped (the standalone loader: each sample of a split at
// most once), with a warning naming the file.
//
//   data::LoadOptions lo;  lo.training = true;  lo.epoch_seed = data::epoch_seed(seed, epoch);
//   data::LoadedBatch lb = data::load_batch(ds, indices, cfg.data, lo);
//   if (lb.batch.batch_size() > 0) ... lb.skipped samples were skipped ...
#pragma once

#include <cstdint>
#include <vector>

#include "data/batch.h"
#include "data/data_config.h"
#include "data/dataset.h"

namespace dtcl::data {

/// What becomes of a sample that is skipped.
enum class SkipAction {
  kReplace,  ///< the next index (cyclically) that loads takes its place
  kDrop,     ///< the batch is built without it
};

struct LoadOptions {
  bool training = true;     ///< collate's `training` (photometric augmentation)
  uint64_t epoch_seed = 0;  ///< collate's `epoch_seed` (data::epoch_seed)
  SkipAction skip_action = SkipAction::kReplace;
  /// Also skip samples without ground truth (MapTR's filter_empty_gt),
  /// whatever data.skip_bad_samples says.
  bool skip_empty_gt = false;
};

struct LoadedBatch {
  Batch batch;          ///< batch_size() 0 when every sample was dropped
  int64_t skipped = 0;  ///< samples skipped (replaced or dropped)
};

/// Loads samples `indices` of `ds` and collates them (see the banner).
/// Throws dtcl::Error(kData, cfg.root) when a replacement is needed and no
/// sample of `ds` loads.
LoadedBatch load_batch(const Dataset& ds, const std::vector<size_t>& indices, const DataConfig& cfg,
                       const LoadOptions& opt);

}  // namespace dtcl::data
