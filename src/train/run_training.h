// One training run from a resolved config, as `dtcl train`, `dtcl ablate`
// and `dtcl demo` do it: work directory and resolved config, the process
// group from torchrun's environment, the task, the trainer, and a summary.
//
//   RunOptions o;  o.work_dir = "work_dirs/x";  o.resume = ResumeFrom::latest();
//   TrainResult r = run_training(load_experiment(cfg_path, sets), o, make_map_task);
//
// `dtcl train --nproc N` re-executes the binary N times through
// launch_local_workers (train/launcher.h); each worker then calls this.
#pragma once

#include <c10/core/Device.h>

#include <functional>
#include <memory>
#include <string>

#include "train/experiment_config.h"
#include "train/trainer.h"

namespace dtcl::train {

struct RunOptions {
  std::string work_dir;        ///< "" = work_dirs/<config name>
  ResumeFrom resume;           ///< fresh, the work dir's latest, or a file
  std::string device;          ///< "" = train.device
  bool deterministic = false;  ///< overrides train.deterministic when true
  std::string command_line;
  /// Run exactly one optimiser step and write nothing but what the task
  /// records (`--dump-step`): no checkpoint, evaluation or logs. One process.
  bool single_step = false;
};

/// Builds what is trained for a config on a device (e.g. make_map_task).
using TaskFactory = std::function<std::unique_ptr<TrainTask>(
    const ExperimentConfig& cfg, const c10::Device& device, Distributed& dist)>;

/// The work directory a run of `cfg` uses when none is given.
std::string default_work_dir(const ExperimentConfig& cfg);

/// Seeds, configures threads and determinism, creates the work directory
/// (an unwritable one is dtcl::Error(kIo)), writes resolved_config.yaml
/// (rank 0), joins the process group, builds the task and trains it.
TrainResult run_training(const ResolvedConfig& rc, const RunOptions& opts,
                         const TaskFactory& make_task);

}  // namespace dtcl::train
