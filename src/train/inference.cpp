#include "train/inference.h"

#include "core/error.h"
#include "core/hash.h"
#include "core/stopwatch.h"
#include "data/loader/collate.h"
#include "eval/map_json.h"
#include "train/method_rules.h"

namespace dtcl::train {
namespace {

at::Tensor move(const at::Tensor& t, const c10::Device& d) { return t.defined() ? t.to(d) : t; }

std::vector<at::Tensor> move_all(const std::vector<at::Tensor>& v, const c10::Device& d) {
  std::vector<at::Tensor> out;
  out.reserve(v.size());
  for (const auto& t : v) out.push_back(move(t, d));
  return out;
}

}  // namespace

data::FrameBatch frame_to(const data::FrameBatch& f, const c10::Device& d) {
  data::FrameBatch o;
  o.images = move(f.images, d);
  o.model2img = move(f.model2img, d);
  o.intrinsics = move(f.intrinsics, d);
  o.cam2model = move(f.cam2model, d);
  o.img_aug = move(f.img_aug, d);
  o.cam_intrinsics = move(f.cam_intrinsics, d);
  o.cam2ego = move(f.cam2ego, d);
  o.model2ego = move(f.model2ego, d);
  o.can_bus = move(f.can_bus, d);
  o.depth = move(f.depth, d);
  o.targets.labels = move_all(f.targets.labels, d);
  o.targets.points = move_all(f.targets.points, d);
  o.targets.semantic_mask = move(f.targets.semantic_mask, d);
  o.targets.instance_masks = move_all(f.targets.instance_masks, d);
  o.targets.bev_seg_mask = move(f.targets.bev_seg_mask, d);
  o.targets.pv_seg_mask = move(f.targets.pv_seg_mask, d);
  o.tokens = f.tokens;
  return o;
}

data::Batch batch_to(const data::Batch& b, const c10::Device& device) {
  data::Batch o;
  o.current = frame_to(b.current, device);
  for (const auto& h : b.history) o.history.push_back(frame_to(h, device));
  o.history2current = move(b.history2current, device);
  o.history2current_se2 = move(b.history2current_se2, device);
  return o;
}

namespace {

// Puts a module in eval mode for a scope and restores its mode after.
class EvalModeScope {
 public:
  explicit EvalModeScope(torch::nn::Module& m) : m_(m), was_training_(m.is_training()) {
    if (was_training_) m_.eval();
  }
  ~EvalModeScope() {
    if (was_training_) m_.train();
  }
  EvalModeScope(const EvalModeScope&) = delete;
  EvalModeScope& operator=(const EvalModeScope&) = delete;

 private:
  torch::nn::Module& m_;
  bool was_training_;
};

}  // namespace

models::MapPredictions forward_with_history(models::DTCLMapper& model, const data::Batch& batch,
                                            std::vector<models::MapPredictions>* history_out) {
  const bool fusion = model->options().model().temporal_fusion != models::TemporalFusionKind::kNone;
  const int64_t K = static_cast<int64_t>(batch.history.size());
  if (history_out != nullptr) history_out->assign(static_cast<size_t>(K), {});
  models::ForwardOptions fo;
  if (K == 0 || (!fusion && history_out == nullptr)) return model->forward(batch.current, fo);
  models::MapPredictions prev;
  {
    // History frames are inputs, not training samples: eval mode (no
    // dropout, BatchNorm on its running statistics, which stay unchanged),
    // no gradient, no one-to-many queries.
    const EvalModeScope eval_mode(*model);
    const torch::NoGradGuard no_grad;
    for (int64_t k = K - 1; k >= 0; --k) {
      models::ForwardOptions hfo;
      hfo.one_to_many = 0;
      if (fusion && prev.bev.defined() && batch.history2current_se2.defined()) {
        // history[k+1] → history[k] = (history[k] → current)⁻¹ · (history[k+1] → current).
        auto a = batch.history2current_se2.select(1, k);
        auto b = batch.history2current_se2.select(1, k + 1);
        hfo.prev_bev = prev.bev;
        hfo.prev2current = torch::matmul(torch::inverse(a), b);
      }
      prev = model->forward(batch.history[static_cast<size_t>(k)], hfo);
      if (history_out != nullptr) (*history_out)[static_cast<size_t>(k)] = prev;
    }
  }
  if (fusion && prev.bev.defined() && batch.history2current_se2.defined()) {
    fo.prev_bev = prev.bev.detach();
    fo.prev2current = batch.history2current_se2.select(1, 0);
  }
  return model->forward(batch.current, fo);
}

void predict_samples(models::DTCLMapper& model, const std::vector<data::Sample>& samples,
                     const std::vector<size_t>& sample_ids, const ExperimentConfig& cfg,
                     const c10::Device& device, SplitPredictions& out, int64_t max_instances,
                     models::MapPredictions* raw_pred, data::FrameBatch* raw_frame) {
  torch::NoGradGuard ng;
  const bool was_training = model->is_training();
  model->eval();
  // The forward reads no targets: skip the raster and depth ones. History
  // frames are read only by a temporal-fusion model.
  data::DataConfig inputs_only = cfg.data;
  inputs_only.rasters = false;
  inputs_only.depth = false;
  if (!inference_uses_history(cfg)) inputs_only.history_frames = 0;
  const data::Batch batch =
      batch_to(data::collate(samples, sample_ids, inputs_only, /*training=*/false, 0), device);
  const Stopwatch forward_time;
  const models::MapPredictions pred = forward_with_history(model, batch, nullptr);
  auto maps = models::decode_predictions(pred, cfg.data.pc_range, max_instances);
  out.forward_seconds += forward_time.seconds();
  if (raw_pred != nullptr) *raw_pred = pred;
  if (raw_frame != nullptr) *raw_frame = batch.current;
  for (size_t b = 0; b < samples.size(); ++b) {
    out.tokens.push_back(samples[b].current.token);
    out.preds.push_back(std::move(maps[b]));
    out.gts.push_back(samples[b].gt);
  }
  if (was_training) model->train();
}

SplitPredictions predict_split(models::DTCLMapper& model, const data::Dataset& ds,
                               const ExperimentConfig& cfg, const c10::Device& device,
                               int64_t max_samples, int64_t max_instances) {
  SplitPredictions out;
  int64_t n = static_cast<int64_t>(ds.size());
  if (max_samples > 0) n = std::min(n, max_samples);
  const int64_t bs = std::max(1, cfg.data.batch_size);
  for (int64_t start = 0; start < n; start += bs) {
    std::vector<data::Sample> samples;
    std::vector<size_t> ids;
    for (int64_t i = start; i < std::min(n, start + bs); ++i) {
      samples.push_back(ds.sample(static_cast<size_t>(i)));
      ids.push_back(static_cast<size_t>(i));
    }
    predict_samples(model, samples, ids, cfg, device, out, max_instances);
  }
  return out;
}

eval::EvalOptions eval_options(const ExperimentConfig& cfg) {
  eval::EvalOptions o;
  o.class_names = cfg.data.classes;
  o.thresholds = cfg.eval.thresholds;
  o.num_sample_points = cfg.eval.num_sample_points;
  o.num_threads = cfg.eval.num_threads;
  return o;
}

eval::EvalResult evaluate_predictions(const SplitPredictions& p, const ExperimentConfig& cfg) {
  std::vector<eval::EvalSample> samples(p.tokens.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    samples[i].token = p.tokens[i];
    samples[i].gts = p.gts[i];
    samples[i].preds = p.preds[i];
  }
  return eval::evaluate(samples, eval_options(cfg));
}

nlohmann::json eval_summary(const eval::EvalResult& r, double fps) {
  nlohmann::json ap = nlohmann::json::object();
  for (size_t c = 0; c < r.class_names.size(); ++c) ap[r.class_names[c]] = r.ap_mean[c];
  return {{"mAP", r.map}, {"AP", ap}, {"fps", fps}};
}

void write_results_json(const std::string& path, const SplitPredictions& p,
                        const ExperimentConfig& cfg, const std::string& config_hash,
                        const std::string& dataset_hash, const std::string& checkpoint) {
  eval::ResultsFile rf;
  rf.meta = eval::make_results_meta(config_hash, dataset_hash, checkpoint);
  rf.tokens = p.tokens;
  rf.vectors = p.preds;
  eval::write_results_file(path, rf, cfg.data.classes);
}

std::string split_hash(const std::string& dataset_name, const std::vector<std::string>& tokens) {
  Hasher h;
  h.update(dataset_name).update("\n");
  for (const auto& t : tokens) h.update(t).update("\n");
  return h.hex();
}

CheckpointMeta load_model_weights(const std::string& path, models::DTCLMapper& model) {
  return load_checkpoint(path, *model, nullptr, /*restore_rng=*/false);
}

}  // namespace dtcl::train
