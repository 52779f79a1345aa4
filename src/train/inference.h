// Inference with a DTCLMapper: a batch moved to a device, the forward of a
// batch with its history (the temporal-fusion baselines get the previous
// frame's BEV), a whole split predicted and scored by the Chamfer-AP
// evaluator, and the MapTR results JSON written with provenance.
//
//   auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
//   load_model_weights("work_dirs/x/best.ckpt", *model);
//   auto ds = data::make_dataset(cfg.data, cfg.data.val_split);
//   SplitPredictions p = predict_split(model, *ds, cfg, device);
//   eval::EvalResult r = evaluate_predictions(p, cfg);
//   write_results_json("results.json", p, cfg, config_hash, ds_hash, ckpt);
#pragma once

#include <c10/core/Device.h>

#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "data/batch.h"
#include "data/dataset.h"
#include "eval/chamfer_ap.h"
#include "eval/consistency/frame_sequence.h"
#include "models/dtcl_mapper.h"
#include "train/checkpoint.h"
#include "train/experiment_config.h"

namespace dtcl::train {

/// Moves every tensor of one frame (targets included) to `device`.
data::FrameBatch frame_to(const data::FrameBatch& f, const c10::Device& device);

/// Moves every tensor of the batch (targets included) to `device`.
data::Batch batch_to(const data::Batch& b, const c10::Device& device);

/// The model's predictions for the current frame of `batch` (in the model's
/// mode). History frames are forwarded only when something reads them: a
/// temporal-fusion model (each frame, oldest first, feeds its BEV to the
/// next) or a caller that asks for their predictions (`history_out`, for
/// AIFCL / MCL: (*history_out)[k] = batch.history[k]'s predictions). They run
/// as MapTR runs them: eval mode (the model's mode restored after), no
/// gradient, no one-to-many queries. `history_out` null = not wanted.
models::MapPredictions forward_with_history(models::DTCLMapper& model, const data::Batch& batch,
                                            std::vector<models::MapPredictions>* history_out);

/// Predictions and GT of a split, in dataset order.
struct SplitPredictions {
  std::vector<std::string> tokens;
  std::vector<std::vector<ScoredInstance>> preds;
  std::vector<std::vector<MapInstance>> gts;
  /// Each sample's scene and model-frame → global pose (for C-mAP).
  std::vector<eval::SequenceFrame> frames;
  double forward_seconds = 0;  ///< model forward + decode only
  double fps() const {
    return forward_seconds > 0 ? static_cast<double>(tokens.size()) / forward_seconds : 0.0;
  }
};

/// Runs the model (eval mode, no grad) on `samples` as one batch and
/// appends their tokens, top `max_instances` predictions and GT to `out`.
/// Only the sensor inputs are collated (no raster or depth targets), so a
/// sample needs no GT and no LiDAR sweep (raw inputs, data/calib).
/// `sample_ids` seed the collation (data::collate). `raw_pred` / `raw_frame`
/// (may be null) receive the forward's MapPredictions and the current
/// frame's inputs on `device` (dtcl infer --raw-out / --raw-detail).
void predict_samples(models::DTCLMapper& model, const std::vector<data::Sample>& samples,
                     const std::vector<size_t>& sample_ids, const ExperimentConfig& cfg,
                     const c10::Device& device, SplitPredictions& out,
                     int64_t max_instances = 50, models::MapPredictions* raw_pred = nullptr,
                     data::FrameBatch* raw_frame = nullptr);

/// Runs the model (eval mode, no grad) over `ds` in batches of
/// data.batch_size; `max_samples` > 0 keeps only the first ones. Keeps the
/// top `max_instances` predictions per sample (decode_predictions).
SplitPredictions predict_split(models::DTCLMapper& model, const data::Dataset& ds,
                               const ExperimentConfig& cfg, const c10::Device& device,
                               int64_t max_samples = 0, int64_t max_instances = 50);

/// Chamfer-AP of the predictions against their GT with the `eval:`
/// thresholds and the config's classes.
eval::EvalResult evaluate_predictions(const SplitPredictions& p, const ExperimentConfig& cfg);
eval::EvalOptions eval_options(const ExperimentConfig& cfg);

/// {"mAP", "AP": {class: AP averaged over thresholds}, "fps"}.
nlohmann::json eval_summary(const eval::EvalResult& r, double fps);

/// Writes the MapTR results JSON of `p` (meta: config hash, dataset hash,
/// checkpoint; per sample its scene and pose) atomically.
void write_results_json(const std::string& path, const SplitPredictions& p,
                        const ExperimentConfig& cfg, const std::string& config_hash,
                        const std::string& dataset_hash, const std::string& checkpoint);

/// A frame's scene and model-frame → global pose (ego2global · model2ego).
eval::SequenceFrame sequence_frame(const data::FrameInfo& f);

/// Hash of a split's identity: its dataset name and sample tokens in order.
std::string split_hash(const std::string& dataset_name, const std::vector<std::string>& tokens);

/// Loads only the model parameters of a training checkpoint (no optimiser,
/// RNG untouched) and returns its metadata.
CheckpointMeta load_model_weights(const std::string& path, models::DTCLMapper& model);

}  // namespace dtcl::train
