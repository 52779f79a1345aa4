// What the trainer trains: a TrainTask owns the model, loads a list of sample
// indices and returns the loss of the loaded samples. The trainer knows
// nothing about cameras or maps, so tests drive it with a tiny regression
// task and the CLI with the DTCLMapper task (train/map_task.h).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "losses/loss_terms.h"
#include "train/distributed.h"

namespace dtcl::train {

/// The loss of one forward: `total` is back-propagated as it is (already
/// normalised for the whole step); `terms` are its named parts.
using LossTerms = losses::LossTerms;

/// The normaliser counts of one optimiser step, in the task's own order
/// (TrainTask::load returns one micro-batch's): summed over this process's
/// micro-batches (`local`) and over every process too (`global`).
struct StepCounts {
  std::vector<double> local;
  std::vector<double> global;
  int world_size = 1;
};

/// The samples of one micro-batch: their indices into the training split and
/// the epoch they are drawn in (which seeds their augmentation).
struct BatchRequest {
  std::vector<int64_t> indices;
  int64_t epoch = 0;
  bool operator==(const BatchRequest& o) const { return indices == o.indices && epoch == o.epoch; }
};

class TrainTask {
 public:
  virtual ~TrainTask() = default;
  virtual torch::nn::Module& model() = 0;
  /// Size of the training split.
  virtual int64_t num_train_samples() const = 0;
  /// Loads the requested samples as the next micro-batch of the step that
  /// begin_step() opened (timed by the trainer as data wait) and returns
  /// the counts its losses are normalised by (e.g. matched instances,
  /// samples), which the trainer sums over the step before any forward.
  virtual std::vector<double> load(const BatchRequest& request) = 0;
  /// Hint: `request` is that of the next load(). A task may start building
  /// that batch in the background so the next load() only waits for what is
  /// left (the default does nothing).
  virtual void prefetch(const BatchRequest& request) { (void)request; }
  /// Opens a step: drops the micro-batches loaded for the previous one.
  virtual void begin_step() {}
  /// Forward and loss of loaded micro-batch `micro` (0-based, in load
  /// order), in training mode, normalised with the step's summed `counts`
  /// so that the sum of the micro-batches' totals is the step's loss.
  virtual LossTerms forward_loss(size_t micro, const StepCounts& counts) = 0;
  /// Called once per step after every backward (and the gradient
  /// all-reduce), before clipping: a task may read the gradients here.
  virtual void after_backward() {}
  /// Called after each optimiser step with its logged terms and total
  /// (summed over the micro-batches, averaged over the processes).
  virtual void after_step(const std::vector<std::string>& term_names,
                          const std::vector<double>& terms, double total) {
    (void)term_names, (void)terms, (void)total;
  }
  /// Evaluates on the validation split; every rank calls it, the result of
  /// rank 0 counts. Returns null when the task has no evaluator; otherwise
  /// an object with at least "mAP".
  virtual nlohmann::json evaluate(Distributed& dist) { return nullptr; }
  /// Hash of the dataset index / cache the task trains on ("" if none).
  virtual std::string dataset_hash() const { return ""; }
};

/// Loads `request` as a step of its own and returns its loss: one forward
/// normalised by its own counts (tests, benchmarks, one-off forwards).
inline LossTerms forward_single(TrainTask& task, const BatchRequest& request) {
  task.begin_step();
  const std::vector<double> c = task.load(request);
  return task.forward_loss(0, StepCounts{c, c, 1});
}

}  // namespace dtcl::train
