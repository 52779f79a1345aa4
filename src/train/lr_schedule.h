// Learning-rate schedule: linear warm-up, then cosine annealing to a floor,
// updated per epoch (mmcv's CosineAnnealing with by_epoch=True, the release's
// setting, model.md §10) or per iteration.
//
//   LrSchedule s(cfg.train.schedule, /*iters_per_epoch=*/100, /*epochs=*/24);
//   for (auto& g : opt.param_groups()) g.options().set_lr(base_lr_of(g) * s.factor(iter));
#pragma once

#include <cstdint>

#include "train/train_config.h"

namespace dtcl::train {

class LrSchedule {
 public:
  /// `iters_per_epoch` optimiser steps per epoch (>= 1), `epochs` (>= 1).
  LrSchedule(const ScheduleConfig& cfg, int64_t iters_per_epoch, int64_t epochs);

  /// Factor (0, 1] applied to every group's base lr at optimiser step `iter`
  /// (0-based). Cosine part, with E = epochs and T = total iterations:
  ///   by epoch:     c = m + (1 - m) · ½ (1 + cos(π · floor(iter / ipe) / E))
  ///   by iteration: c = m + (1 - m) · ½ (1 + cos(π · iter / T))
  /// with m = min_lr_ratio. During warm-up (iter < W) the cosine value is
  /// multiplied by 1 - (1 - iter / W) (1 - warmup_ratio), as mmcv does.
  double factor(int64_t iter) const;

  int64_t total_iters() const { return iters_per_epoch_ * epochs_; }
  int64_t iters_per_epoch() const { return iters_per_epoch_; }

 private:
  ScheduleConfig cfg_;
  int64_t iters_per_epoch_;
  int64_t epochs_;
};

}  // namespace dtcl::train
