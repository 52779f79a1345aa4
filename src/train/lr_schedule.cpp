#include "train/lr_schedule.h"

#include <cmath>

#include "core/error.h"

namespace dtcl::train {

LrSchedule::LrSchedule(const ScheduleConfig& cfg, int64_t iters_per_epoch, int64_t epochs)
    : cfg_(cfg), iters_per_epoch_(iters_per_epoch), epochs_(epochs) {
  DTCL_CHECK(iters_per_epoch >= 1, ErrorKind::kConfig, "train",
             "an epoch has no optimiser step (fewer samples than one effective batch)");
  DTCL_CHECK(epochs >= 1, ErrorKind::kConfig, "train.epochs", "must be >= 1, got ", epochs);
}

double LrSchedule::factor(int64_t iter) const {
  const double kPi = std::acos(-1.0);
  double progress;
  if (cfg_.by_epoch) {
    progress = static_cast<double>(iter / iters_per_epoch_) / static_cast<double>(epochs_);
  } else {
    progress = static_cast<double>(iter) / static_cast<double>(total_iters());
  }
  if (progress > 1.0) progress = 1.0;
  const double m = cfg_.min_lr_ratio;
  double f = m + (1.0 - m) * 0.5 * (1.0 + std::cos(kPi * progress));
  if (iter < cfg_.warmup_iters) {
    const double k =
        (1.0 - static_cast<double>(iter) / cfg_.warmup_iters) * (1.0 - cfg_.warmup_ratio);
    f *= 1.0 - k;
  }
  return f;
}

}  // namespace dtcl::train
