// Prediction with a DTCLMapper: samples → batch → model → scored map
// instances, a whole split predicted and scored by the Chamfer-AP evaluator,
// and the MapTR results JSON written with provenance.
//
//   auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
//   train::load_model_weights("work_dirs/x/best.ckpt", model);
//   auto ds = data::make_dataset(cfg.data, cfg.data.val_split);
//   predict::SplitPredictions p = predict::predict_split(model, *ds, cfg.data, device);
//   eval::EvalResult r = predict::evaluate_predictions(p, cfg.data, cfg.eval);
//   predict::write_results_json("results.json", p, cfg.data.classes, config_hash, ds_hash, ckpt);
#pragma once

#include <c10/core/Device.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "data/batch.h"
#include "data/data_config.h"
#include "data/dataset.h"
#include "eval/chamfer_ap.h"
#include "eval/eval_config.h"
#include "eval/frame_sequence.h"
#include "models/dtcl_mapper.h"

namespace dtcl::predict {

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

/// The sensor inputs of `samples` as one batch on `device`: no raster or
/// depth targets (a sample needs no GT and no LiDAR sweep), history frames
/// only when `with_history` (data.history_frames of them); the can_bus
/// deltas still refer to each sample's previous frame. `sample_ids` seed
/// the collation (data::collate).
data::Batch collate_inputs(const std::vector<data::Sample>& samples,
                           const std::vector<size_t>& sample_ids, const data::DataConfig& data,
                           bool with_history, const c10::Device& device);

/// Appends `sample`'s token, GT and scene / pose with its predictions.
void append_prediction(SplitPredictions& out, const data::Sample& sample,
                       std::vector<ScoredInstance> preds);

/// Runs the model (eval mode for the call, no grad) on `samples` as one
/// batch and appends their tokens, top `max_instances` predictions and GT to
/// `out`. Only the sensor inputs are collated (no raster or depth targets),
/// so a sample needs no GT and no LiDAR sweep (raw inputs, data/calib);
/// history frames only for a temporal-fusion model. `sample_ids` seed the
/// collation (data::collate). `raw_pred` / `raw_frame` (may be null) receive
/// the forward's MapPredictions and the current frame's inputs on `device`
/// (dtcl infer --raw-out / --raw-detail).
void predict_samples(models::DTCLMapper& model, const std::vector<data::Sample>& samples,
                     const std::vector<size_t>& sample_ids, const data::DataConfig& data,
                     const c10::Device& device, SplitPredictions& out, int64_t max_instances = 50,
                     models::MapPredictions* raw_pred = nullptr,
                     data::FrameBatch* raw_frame = nullptr);

/// Runs the model over `ds` in batches of data.batch_size; `max_samples` > 0
/// keeps only the first ones. Keeps the top `max_instances` predictions per
/// sample (decode_predictions).
SplitPredictions predict_split(models::DTCLMapper& model, const data::Dataset& ds,
                               const data::DataConfig& data, const c10::Device& device,
                               int64_t max_samples = 0, int64_t max_instances = 50);

/// The evaluator's options: the `eval:` thresholds and the config's classes.
eval::EvalOptions eval_options(const data::DataConfig& data, const eval::EvalConfig& ev);

/// Chamfer-AP of the predictions against their GT.
eval::EvalResult evaluate_predictions(const SplitPredictions& p, const data::DataConfig& data,
                                      const eval::EvalConfig& ev);

/// {"mAP", "AP": {class: AP averaged over thresholds}, "fps"}.
nlohmann::json eval_summary(const eval::EvalResult& r, double fps);

/// Writes the MapTR results JSON of `p` (meta: config hash, dataset hash,
/// checkpoint; per sample its scene and pose) atomically.
void write_results_json(const std::string& path, const SplitPredictions& p,
                        const std::vector<std::string>& classes, const std::string& config_hash,
                        const std::string& dataset_hash, const std::string& checkpoint);

/// A frame's scene and model-frame → global pose (ego2global · model2ego).
eval::SequenceFrame sequence_frame(const data::FrameInfo& f);

/// Hash of a split's identity: its dataset name and sample tokens in order.
std::string split_hash(const std::string& dataset_name, const std::vector<std::string>& tokens);

}  // namespace dtcl::predict
