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

#include "train/distributed.h"

namespace dtcl::train {

/// The loss of one forward: `total` (scalar, mean over the local samples) is
/// back-propagated; `terms` are its named parts for logging and the
/// non-finite guard.
struct LossTerms {
  torch::Tensor total;
  std::vector<std::pair<std::string, torch::Tensor>> terms;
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
  /// Loads the requested training samples for the next forward_loss (timed
  /// by the trainer as data wait).
  virtual void load(const BatchRequest& request) = 0;
  /// Hint: `request` is that of the next load(). A task may start building
  /// that batch in the background so the next load() only waits for what is
  /// left (the default does nothing).
  virtual void prefetch(const BatchRequest& request) { (void)request; }
  /// Forward and loss of the loaded samples, in training mode. `dist` lets a
  /// loss all-reduce its normaliser (number of positives).
  virtual LossTerms forward_loss(Distributed& dist) = 0;
  /// Evaluates on the validation split; every rank calls it, the result of
  /// rank 0 counts. Returns null when the task has no evaluator; otherwise
  /// an object with at least "mAP".
  virtual nlohmann::json evaluate(Distributed& dist) { return nullptr; }
  /// Hash of the dataset index / cache the task trains on ("" if none).
  virtual std::string dataset_hash() const { return ""; }
};

}  // namespace dtcl::train
