#include "train/stop_policy.h"

#include "train/signals.h"

namespace dtcl::train {

StopVotes StopPolicy::local_votes() const {
  StopVotes v;
  v.signal = StopSignals::requested();
  v.over_budget = budget_minutes_ > 0 && since_start_.seconds() > budget_minutes_ * 60.0;
  return v;
}

StopReason StopPolicy::decide(const StopVotes& any_rank, int64_t iters_done) const {
  if (any_rank.signal) return StopReason::kSignal;
  if (any_rank.over_budget) return StopReason::kTimeBudget;
  // max_iters counts the run's steps, as mmcv's: a resumed run stops where
  // the uninterrupted one would.
  if (max_iters_ > 0 && iters_done >= max_iters_) return StopReason::kMaxIters;
  return StopReason::kNone;
}

}  // namespace dtcl::train
