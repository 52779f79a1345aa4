// What a run reports about its steps and evaluations (rank 0 writes): the
// progress bar with the loss terms and data share, the projected wall time
// after three steps, metrics.jsonl and TensorBoard records every
// train.log_interval steps and at a run's last step (averaged over the
// window since the last record), and each evaluation.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/metrics_writer.h"
#include "core/progress.h"
#include "core/stopwatch.h"
#include "train/lr_schedule.h"
#include "train/step_runner.h"
#include "writers/tfevents.h"

namespace dtcl::train {

struct StepLoggerOptions {
  bool is_main = true;
  /// Where metrics.jsonl and tb/ go ("" or !write_files: nowhere).
  std::string work_dir;
  bool write_files = true;
  int log_interval = 1;
  int64_t start_iter = 0;  ///< this run's first step
  int64_t total_iters = 0;
  int64_t iters_per_epoch = 1;
  double base_lr = 0;  ///< lr at schedule factor 1 (logged as base_lr · factor)
};

class StepLogger {
 public:
  StepLogger(const StepLoggerOptions& opts, const LrSchedule& schedule);

  /// After step `iter` (1-based: steps done) with its stats; `last_step`
  /// forces the record whatever the interval.
  void step(int64_t iter, const StepStats& s, bool last_step);
  /// An evaluation record (with "iter", "epoch" and usually "mAP").
  void eval(const nlohmann::json& ev, int64_t iter);
  /// Ends the progress bar.
  void finish() { bar_.finish(); }

 private:
  void progress(int64_t iter, const StepStats& s);
  void record(int64_t iter, const StepStats& s);

  StepLoggerOptions opts_;
  const LrSchedule& schedule_;
  std::unique_ptr<MetricsWriter> metrics_;
  std::unique_ptr<writers::TfEventsWriter> tb_;
  Progress bar_;
  Stopwatch since_start_;
  bool projected_ = false;
  double window_data_ = 0, window_total_ = 0;
  int64_t window_iters_ = 0;
};

/// "%.4g" of v: how the training log prints numbers.
std::string log_number(double v);

}  // namespace dtcl::train
