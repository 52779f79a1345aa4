// Which samples each forward of a run sees. Every epoch e is a permutation
// of [0, N) seeded by (seed, e). An optimiser step consumes A × W × B samples
// (accumulation × world size × batch); forward a of rank r takes the B
// samples starting at step·A·W·B + a·W·B + r·B. So W processes of batch B
// see the same samples per step as one process of batch W·B, and a resumed
// run continues exactly where its checkpoint stopped.
//
//   ShardLayout s{/*num_samples=*/n, /*seed=*/cfg.seed, /*batch_size=*/2};
//   BatchRequest r = s.request(iter, /*micro=*/0, dist.rank());
#pragma once

#include <cstdint>
#include <vector>

#include "train/train_task.h"

namespace dtcl::train {

struct ShardLayout {
  int64_t num_samples = 0;
  int64_t seed = 0;
  int batch_size = 1;  ///< B: samples per process per forward
  int accumulate = 1;  ///< A: forwards per optimiser step
  int world_size = 1;  ///< W: processes

  int64_t samples_per_step() const {
    return static_cast<int64_t>(accumulate) * world_size * batch_size;
  }
  /// Whole optimiser steps per epoch (the rest of the permutation is unused).
  int64_t iters_per_epoch() const { return num_samples / samples_per_step(); }
  /// Throws dtcl::Error(kConfig, "data.batch_size") when the split holds
  /// fewer samples than one optimiser step consumes.
  void check() const;
  /// Sample indices of forward `micro` (0 ≤ micro < accumulate) of optimiser
  /// step `iter` on `rank`.
  std::vector<int64_t> indices(int64_t iter, int micro, int rank) const;
  /// indices() with the epoch they are drawn in.
  BatchRequest request(int64_t iter, int micro, int rank) const {
    return BatchRequest{indices(iter, micro, rank), iter / iters_per_epoch()};
  }
};

}  // namespace dtcl::train
