// The training loop: sharded seeded sampling (train/shard_layout.h),
// gradient accumulation, distributed gradient averaging, global-norm
// clipping, the non-finite guard and AdamW under the warm-up + cosine
// schedule (train/step_runner.h), periodic evaluation and atomic checkpoints
// (train/eval_checkpoint_policy.h), exact resume (train/resume.h), SIGINT /
// SIGTERM and the time budget (train/stop_policy.h), and a progress bar,
// metrics.jsonl and TensorBoard scalars (train/step_logger.h).
//
// What is trained is a TrainTask (train/train_task.h): the model, how to
// load a list of sample indices, and the loss of the loaded samples.
//
//   Trainer trainer(opts, task, dist);
//   TrainResult r = trainer.run();
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "train/distributed.h"
#include "train/optimizer.h"
#include "train/resume.h"
#include "train/shard_layout.h"
#include "train/train_config.h"
#include "train/train_task.h"

namespace dtcl::train {

struct TrainerOptions {
  TrainConfig cfg;
  /// Samples per process per forward (the config's data.batch_size).
  int batch_size = 1;
  int64_t seed = 0;
  std::string work_dir;
  std::string config_yaml;
  std::string config_hash;
  std::string command_line;
  ResumeFrom resume;
  /// Write metrics.jsonl and TensorBoard files (rank 0 only in any case).
  bool write_logs = true;
};

struct TrainResult {
  int64_t start_iter = 0;      ///< first optimiser step of this run (> 0 after resume)
  int64_t end_iter = 0;        ///< optimiser steps completed
  int64_t total_iters = 0;     ///< steps of the whole schedule
  std::vector<double> losses;  ///< total loss of each step run, averaged over ranks
  int64_t skipped_steps = 0;   ///< steps skipped by the non-finite guard
  nlohmann::json last_eval;    ///< last evaluation record (null if none)
  std::string last_checkpoint;
  bool interrupted = false;  ///< stopped by SIGINT / SIGTERM
  bool completed = false;    ///< reached the end of the schedule
  double wall_seconds = 0;
  double data_seconds = 0;
};

class Trainer {
 public:
  Trainer(TrainerOptions opts, TrainTask& task, Distributed& dist);
  TrainResult run();

 private:
  /// The learning rate at schedule factor 1: optimizer.lr, scaled by
  /// effective batch / optimizer.reference_batch when that is set.
  double base_lr(const ShardLayout& layout) const;
  /// The "effective batch ... iterations" and parameter-group lines.
  void log_setup(const ShardLayout& layout, double lr, int64_t total,
                 const std::vector<ParamGroup>& groups) const;

  TrainerOptions opts_;
  TrainTask& task_;
  Distributed& dist_;
};

}  // namespace dtcl::train
