#include "train/map_task.h"

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "data/loader/collate.h"
#include "data/loader/load_batch.h"
#include "models/pretrained.h"
#include "train/inference.h"
#include "train/method_rules.h"

namespace dtcl::train {

losses::CriterionOptions criterion_options(const ExperimentConfig& cfg) {
  losses::CriterionOptions co;
  co.loss = cfg.loss;
  co.range = Range2d::from_pc_range(cfg.data.pc_range);
  co.num_classes = static_cast<int64_t>(cfg.data.classes.size());
  return co;
}

MapTask::MapTask(const ExperimentConfig& cfg, const c10::Device& device, MapTaskOptions opts)
    : cfg_(cfg), device_(device), opts_(std::move(opts)),
      ahead_([this](const BatchRequest& r) { return build_batch(r); }) {
  train_ds_ = data::make_dataset(cfg_.data, cfg_.data.train_split);
  DTCL_CHECK(train_ds_->size() > 0, ErrorKind::kData, cfg_.data.root,
             "training split '", cfg_.data.train_split, "' has no samples");
  model_ = models::build_model(cfg_.model, data::model_data_spec(cfg_.data));
  if (opts_.load_pretrained) {
    models::load_pretrained_backbone(*model_->backbone, cfg_.model.backbone.pretrained);
  }
  model_->to(device_);
  losses::CriterionOptions co = criterion_options(cfg_);
  // The positive count is averaged over processes (MapTR's reduce_mean).
  co.reduce_num_pos = [this](double n) {
    return dist_ != nullptr ? dist_->allreduce_sum(n) / dist_->world_size() : n;
  };
  criterion_ = std::make_unique<losses::Criterion>(co);
  dataset_hash_ = split_hash(train_ds_->name(), {std::to_string(train_ds_->size())});
}

int64_t MapTask::num_train_samples() const { return static_cast<int64_t>(train_ds_->size()); }

data::Batch MapTask::build_batch(const BatchRequest& request) const {
  // The per-sample augmentation is seeded by (seed, epoch, sample index):
  // each epoch draws new jitter, and a resumed run draws the same as the
  // run it continues. A sample whose files fail mid-run stops the run, or
  // with data.skip_bad_samples is replaced by the next one that loads.
  data::LoadOptions lo;
  lo.training = true;
  lo.epoch_seed = data::epoch_seed(static_cast<uint64_t>(cfg_.seed), request.epoch);
  lo.skip_action = data::SkipAction::kReplace;
  const std::vector<size_t> indices(request.indices.begin(), request.indices.end());
  return data::load_batch(*train_ds_, indices, cfg_.data, lo).batch;
}

void MapTask::load(const BatchRequest& request) {
  batch_ = batch_to(ahead_.get(request), device_);
  ++loads_;
}

void MapTask::prefetch(const BatchRequest& request) { ahead_.prefetch(request); }

LossTerms MapTask::forward_loss(Distributed& dist) {
  DTCL_CHECK(batch_.batch_size() > 0, ErrorKind::kRuntime, "train", "forward_loss before load");
  dist_ = &dist;
  std::vector<models::MapPredictions> hist;
  const models::MapPredictions pred =
      forward_with_history(model_, batch_, losses_read_history(cfg_) ? &hist : nullptr);
  // A non-finite term comes back as a NaN total and that term's value; the
  // trainer's guard names it, skips the step and stops after too many.
  const losses::LossTerms t = (*criterion_)(pred, hist, batch_);
  LossTerms out;
  out.total = t.total;
  t.for_each([&](const std::string& name, const at::Tensor& v) {
    out.terms.emplace_back(name, v.detach());
  });
  return out;
}

nlohmann::json MapTask::evaluate(Distributed& dist) {
  if (!val_ds_) val_ds_ = data::make_dataset(cfg_.data, cfg_.data.val_split);
  const SplitPredictions p =
      predict_split(model_, *val_ds_, cfg_, device_, opts_.max_eval_samples);
  const eval::EvalResult r = evaluate_predictions(p, cfg_);
  nlohmann::json j = eval_summary(r, p.fps());
  j["num_samples"] = r.num_samples;
  ++evals_;
  if (!opts_.results_dir.empty() && dist.is_main()) {
    io::make_dirs(opts_.results_dir);
    const std::string vh = split_hash(val_ds_->name(), p.tokens);
    const std::string name = "in-training evaluation " + std::to_string(evals_);
    write_results_json(opts_.results_dir + "/results_latest.json", p, cfg_, opts_.config_hash, vh,
                       name);
    j["results"] = opts_.results_dir + "/results_latest.json";
  }
  return j;
}

TaskFactory map_task_factory(MapTaskOptions opts) {
  return [opts](const ExperimentConfig& cfg, const c10::Device& device,
                Distributed&) -> std::unique_ptr<TrainTask> {
    return std::make_unique<MapTask>(cfg, device, opts);
  };
}

std::unique_ptr<TrainTask> make_map_task(const ExperimentConfig& cfg, const c10::Device& device,
                                         Distributed&) {
  return std::make_unique<MapTask>(cfg, device);
}

}  // namespace dtcl::train
