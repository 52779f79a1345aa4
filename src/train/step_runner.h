// One optimiser step: the A micro-batches of this rank loaded (hinting the
// next one each time) and their normaliser counts summed over the step and
// the ranks, A forwards and backwards of the step-normalised totals, the
// gradient all-reduce, loss unscaling, the task's gradient hook, global-norm
// clipping, one read and one all-reduce of the logged terms and stop votes,
// the non-finite guard, and AdamW at the scheduled learning rate.
//
//   StepRunner step(task, dist, cfg, layout, groups, *opt, schedule);
//   StepStats s = step.run(iter, total, stop);
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

#include "train/distributed.h"
#include "train/grad_clip.h"
#include "train/lr_schedule.h"
#include "train/optimizer.h"
#include "train/shard_layout.h"
#include "train/stop_policy.h"
#include "train/train_task.h"

namespace dtcl::train {

/// What one step did, the same on every rank.
struct StepStats {
  std::vector<std::string> term_names;
  std::vector<double> terms;  ///< each term, summed over forwards, mean over ranks
  double total = 0;           ///< the total loss, summed over forwards, mean over ranks
  double grad_norm = 0;       ///< this rank's global norm before clipping
  bool stepped = true;        ///< false: skipped by the non-finite guard
  StopVotes votes;            ///< a vote of any rank
  double data_seconds = 0;    ///< this rank's wait for its batches
  double seconds = 0;         ///< this rank's wall time of the step
};

class StepRunner {
 public:
  /// Checks that mixed precision (train.amp) has a CUDA model.
  StepRunner(TrainTask& task, Distributed& dist, const TrainConfig& cfg, ShardLayout layout,
             const std::vector<ParamGroup>& groups, torch::optim::Optimizer& opt,
             const LrSchedule& schedule);

  /// Runs step `iter` of a schedule of `total` steps; `stop` gives this
  /// rank's votes after the backward passes.
  StepStats run(int64_t iter, int64_t total, const StopPolicy& stop);

 private:
  /// The loads, forwards and backwards of the step: fills term_names, the
  /// rank-local terms and total of the step, and the data wait.
  void accumulate(int64_t iter, int64_t total, StepStats& s);
  /// All-reduces the terms, the total and the votes; averages over ranks.
  void share(StepStats& s, const StopVotes& local);

  TrainTask& task_;
  Distributed& dist_;
  const TrainConfig& cfg_;
  ShardLayout layout_;
  const std::vector<ParamGroup>& groups_;
  torch::optim::Optimizer& opt_;
  const LrSchedule& schedule_;
  std::vector<torch::Tensor> params_;
  NonFiniteGuard guard_;
  /// Static loss scale as in the release (fp16, 512) with train.amp, else
  /// 1; overflowing steps are caught by the guard on the gradient norm.
  double loss_scale_;
};

}  // namespace dtcl::train
