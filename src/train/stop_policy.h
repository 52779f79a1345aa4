// When a run stops before its schedule ends: a SIGINT / SIGTERM, the time
// budget (train.time_budget_minutes) or train.max_iters steps of the run
// (counted from step 0, so a resumed run stops where an uninterrupted one would).
// Each rank votes after its step; the votes are all-reduced with the step's
// logged terms (train/step_runner.h), so every rank takes the same decision.
#pragma once

#include <cstdint>

#include "core/stopwatch.h"
#include "train/train_config.h"

namespace dtcl::train {

struct StopVotes {
  bool signal = false;       ///< SIGINT / SIGTERM received
  bool over_budget = false;  ///< past train.time_budget_minutes
};

enum class StopReason { kNone, kSignal, kTimeBudget, kMaxIters };

class StopPolicy {
 public:
  /// Starts the time-budget clock; `start_iter` is this run's first step.
  StopPolicy(const TrainConfig& cfg, int64_t start_iter)
      : budget_minutes_(cfg.time_budget_minutes),
        max_iters_(cfg.max_iters),
        start_iter_(start_iter) {}

  /// This rank's votes now.
  StopVotes local_votes() const;

  /// The decision after `iters_done` steps given the votes of all ranks (a
  /// vote of any rank counts): a signal first, then the budget, then max_iters.
  StopReason decide(const StopVotes& any_rank, int64_t iters_done) const;

 private:
  double budget_minutes_;
  int64_t max_iters_;
  int64_t start_iter_;
  Stopwatch since_start_;
};

}  // namespace dtcl::train
