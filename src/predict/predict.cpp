#include "predict/predict.h"

#include <algorithm>

#include "core/hash.h"
#include "core/stopwatch.h"
#include "data/batch_device.h"
#include "data/loader/collate.h"
#include "eval/map_json.h"
#include "models/eval_mode_scope.h"
#include "models/history_unroll.h"

namespace dtcl::predict {

data::Batch collate_inputs(const std::vector<data::Sample>& samples,
                           const std::vector<size_t>& sample_ids, const data::DataConfig& data,
                           bool with_history, const c10::Device& device) {
  // The forward reads no targets: skip the raster and depth ones.
  data::DataConfig inputs_only = data;
  inputs_only.rasters = false;
  inputs_only.depth = false;
  if (!with_history) inputs_only.history_frames = 0;
  return data::to_device(data::collate(samples, sample_ids, inputs_only, /*training=*/false, 0),
                         device);
}

void append_prediction(SplitPredictions& out, const data::Sample& sample,
                       std::vector<ScoredInstance> preds) {
  out.tokens.push_back(sample.current.token);
  out.preds.push_back(std::move(preds));
  out.gts.push_back(sample.gt);
  out.frames.push_back(sequence_frame(sample.current));
}

void predict_samples(models::DTCLMapper& model, const std::vector<data::Sample>& samples,
                     const std::vector<size_t>& sample_ids, const data::DataConfig& data,
                     const c10::Device& device, SplitPredictions& out, int64_t max_instances,
                     models::MapPredictions* raw_pred, data::FrameBatch* raw_frame) {
  const torch::NoGradGuard no_grad;
  const models::EvalModeScope eval_mode(*model);
  // History frames are read only by a temporal-fusion model.
  const bool fusion = model->options().model().fusion.kind != models::TemporalFusionKind::kNone;
  const data::Batch batch = collate_inputs(samples, sample_ids, data, fusion, device);
  const Stopwatch forward_time;
  const models::MapPredictions pred = models::forward_with_history(model, batch, nullptr);
  auto maps = models::decode_predictions(pred, data.pc_range, max_instances);
  out.forward_seconds += forward_time.seconds();
  if (raw_pred != nullptr) *raw_pred = pred;
  if (raw_frame != nullptr) *raw_frame = batch.current;
  for (size_t b = 0; b < samples.size(); ++b)
    append_prediction(out, samples[b], std::move(maps[b]));
}

SplitPredictions predict_split(models::DTCLMapper& model, const data::Dataset& ds,
                               const data::DataConfig& data, const c10::Device& device,
                               int64_t max_samples, int64_t max_instances) {
  SplitPredictions out;
  int64_t n = static_cast<int64_t>(ds.size());
  if (max_samples > 0) n = std::min(n, max_samples);
  const int64_t bs = std::max(1, data.batch_size);
  for (int64_t start = 0; start < n; start += bs) {
    std::vector<data::Sample> samples;
    std::vector<size_t> ids;
    for (int64_t i = start; i < std::min(n, start + bs); ++i) {
      samples.push_back(ds.sample(static_cast<size_t>(i)));
      ids.push_back(static_cast<size_t>(i));
    }
    predict_samples(model, samples, ids, data, device, out, max_instances);
  }
  return out;
}

eval::EvalOptions eval_options(const data::DataConfig& data, const eval::EvalConfig& ev) {
  eval::EvalOptions o;
  o.class_names = data.classes;
  o.thresholds = ev.thresholds;
  o.num_sample_points = ev.num_sample_points;
  o.num_threads = ev.num_threads;
  return o;
}

eval::EvalResult evaluate_predictions(const SplitPredictions& p, const data::DataConfig& data,
                                      const eval::EvalConfig& ev) {
  std::vector<eval::EvalSample> samples(p.tokens.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    samples[i].token = p.tokens[i];
    samples[i].gts = p.gts[i];
    samples[i].preds = p.preds[i];
  }
  return eval::evaluate(samples, eval_options(data, ev));
}

nlohmann::json eval_summary(const eval::EvalResult& r, double fps) {
  nlohmann::json ap = nlohmann::json::object();
  for (size_t c = 0; c < r.class_names.size(); ++c) ap[r.class_names[c]] = r.ap_mean[c];
  return {{"mAP", r.map}, {"AP", ap}, {"fps", fps}};
}

void write_results_json(const std::string& path, const SplitPredictions& p,
                        const std::vector<std::string>& classes, const std::string& config_hash,
                        const std::string& dataset_hash, const std::string& checkpoint) {
  eval::ResultsFile rf;
  rf.meta = eval::make_results_meta(config_hash, dataset_hash, checkpoint);
  rf.tokens = p.tokens;
  rf.vectors = p.preds;
  if (p.frames.size() == p.tokens.size()) rf.sequence.frames = p.frames;
  eval::write_results_file(path, rf, classes);
}

eval::SequenceFrame sequence_frame(const data::FrameInfo& f) {
  const Pose3 m2g = f.ego2global * f.model2ego;
  const Eigen::Matrix3d r = m2g.rotation.toRotationMatrix();
  eval::SequenceFrame s;
  s.scene = f.scene;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) s.pose.rotation[static_cast<size_t>(3 * i + j)] = r(i, j);
    s.pose.translation[static_cast<size_t>(i)] = m2g.translation(i);
  }
  return s;
}

std::string split_hash(const std::string& dataset_name, const std::vector<std::string>& tokens) {
  Hasher h;
  h.update(dataset_name).update("\n");
  for (const auto& t : tokens) h.update(t).update("\n");
  return h.hex();
}

}  // namespace dtcl::predict
