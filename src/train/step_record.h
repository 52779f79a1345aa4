// The record of one optimiser step (`dtcl train CONFIG --dump-step DIR`):
// everything the step computed, in a fixed layout that an outside check
// replays with MapTR's own head, assigner, losses and backward.
//
//   DIR/index.json  {"format": "dtcl-step-1", "config_hash", "samples": [token],
//                    "terms": {name: value}, "num_pos", "total",
//                    "files": {file: {"shape", "dtype", "what"}}}
//   per sample s (batch order over the step's micro-batches):
//     s{s}_img.npy f32 [N, 3, H, W]      the tensor the backbone receives (after GridMask)
//     s{s}_lidar2img.npy f64 [N, 4, 4]   model frame → padded image pixels
//     s{s}_can_bus.npy f64 [18]
//     s{s}_camera2ego / _camera_intrinsics / _img_aug_matrix f64 [N, 4, 4], s{s}_lidar2ego [4, 4]
//     (LSS) s{s}_gt_labels.npy i64 [G], s{s}_gt_pts_{g}.npy f64 [K, 2], s{s}_gt_shifts.npy f32 [G,
//     S, P, 2]
//   pred_cls f32 [L, B, Q, C] (logits), pred_pts f32 [L, B, Q, P, 2] (normalised), *_one2many,
//   pred_depth (LSS); assign_l{l}_s{s}.npy i64 [G, 2] (query, ordering) per GT instance;
//   grad/<MapTR key>.npy f32 for every trainable parameter (grad/ours/<name>.npy without one).
// docs/losses.md describes each file and how the replay reads it.
//
//   StepRecorder rec(dir, cfg, config_hash);
//   task.set_recorder(&rec);     // MapTask feeds add_forward / add_gradients
//   ... one optimiser step ...
//   rec.finish(stats.term_names, stats.terms, stats.total);
#pragma once

#include <torch/torch.h>

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/batch.h"
#include "losses/criterion.h"
#include "models/map_predictions.h"
#include "train/experiment_config.h"

namespace dtcl::train {

class StepRecorder {
 public:
  /// Creates `dir` (and dir/grad, dir/grad/ours).
  StepRecorder(std::string dir, const ExperimentConfig& cfg, std::string config_hash);

  /// One forward of the step: its inputs and targets per sample, the
  /// predictions, the matching of every layer and the normaliser.
  void add_forward(const data::Batch& batch, const models::MapPredictions& pred,
                   const std::vector<models::MapPredictions>& history,
                   const losses::CriterionOutput& out);
  /// The gradient of every trainable parameter after the step's backward,
  /// named by the MapTR key it converts from.
  void add_gradients(torch::nn::Module& model);
  /// Writes the prediction stacks and index.json with the step's logged
  /// terms (summed over its micro-batches) and total.
  void finish(const std::vector<std::string>& term_names, const std::vector<double>& terms,
              double total);

  const std::string& dir() const { return dir_; }
  int64_t num_samples() const { return static_cast<int64_t>(tokens_.size()); }

 private:
  void write(const std::string& name, const at::Tensor& t, const std::string& what);
  /// A per-micro-batch tensor, concatenated along `batch_dim` at finish().
  void keep_pred(const std::string& name, const at::Tensor& t, int64_t batch_dim,
                 const std::string& what);
  /// VPPSM's selection, AIFCL's sets and instances, MCL's grids.
  void add_dtcl_terms(const models::MapPredictions& pred, const losses::CriterionOutput& out,
                      int64_t s0);

  std::string dir_;
  const ExperimentConfig& cfg_;
  std::string config_hash_;
  std::vector<std::string> tokens_;
  double num_pos_ = 0;
  /// Prediction tensors per micro-batch, concatenated along B at finish().
  std::map<std::string, std::vector<at::Tensor>> preds_;
  std::map<std::string, std::string> pred_what_;
  std::map<std::string, int64_t> pred_batch_dim_;
  nlohmann::json files_ = nlohmann::json::object();
};

}  // namespace dtcl::train
