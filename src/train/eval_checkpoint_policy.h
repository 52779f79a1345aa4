// When a run evaluates and writes checkpoints. After a step that ends an
// epoch, every train.eval_interval epochs: evaluate. Checkpoint every
// checkpoint.interval_epochs epochs, every checkpoint.interval_iters steps,
// and whenever an evaluation sets a new best mAP (also kept as best.ckpt when
// checkpoint.save_best). A run that stops early evaluates once more (unless
// a signal stopped it: the user wants out now, so it only saves) and saves;
// the end of the schedule evaluates and saves.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "train/checkpoint.h"
#include "train/distributed.h"
#include "train/step_logger.h"
#include "train/stop_policy.h"
#include "train/train_task.h"

namespace dtcl::train {

class EvalCheckpointPolicy {
 public:
  /// `ckpts` may be null (no work dir: nothing is saved); `meta` is the
  /// run's checkpoint record (kept up to date with the latest evaluation
  /// and best mAP).
  EvalCheckpointPolicy(TrainTask& task, Distributed& dist, const TrainConfig& cfg,
                       int64_t iters_per_epoch, CheckpointManager* ckpts,
                       torch::optim::Optimizer* opt, CheckpointMeta& meta, StepLogger& logger);

  /// What the periodic part did after a step.
  struct Periodic {
    bool evaluated = false;
    bool best = false;  ///< the evaluation set a new best (and save_best is on)
  };
  /// After step `iter` of the schedule (not its last): evaluates when due;
  /// checkpoints when due unless `stopping` (at_stop saves then).
  Periodic after_step(int64_t iter, bool stopping);
  /// The run stops early after step `iter` for `reason`.
  void at_stop(int64_t iter, StopReason reason, const Periodic& periodic);
  /// The schedule is done.
  void at_end(int64_t iter);

  const nlohmann::json& last_eval() const { return last_eval_; }
  const std::string& last_checkpoint() const { return last_checkpoint_; }

 private:
  /// Evaluates (model in eval mode, no grad) and logs; returns whether rank
  /// 0 saw a new best mAP that is to be kept (every rank gets the answer).
  bool evaluate(int64_t iter);
  /// Saves on rank 0 (and best.ckpt when `best`); every rank waits.
  void save(int64_t iter, bool best);

  TrainTask& task_;
  Distributed& dist_;
  const TrainConfig& cfg_;
  int64_t ipe_;
  CheckpointManager* ckpts_;
  torch::optim::Optimizer* opt_;
  CheckpointMeta& meta_;
  StepLogger& logger_;
  nlohmann::json last_eval_;
  std::string last_checkpoint_;
};

}  // namespace dtcl::train
