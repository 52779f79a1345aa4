#include "train/map_task.h"

#include "core/cpu_features.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "core/random.h"
#include "data/batch_device.h"
#include "data/dataset_factory.h"
#include "data/loader/collate.h"
#include "data/loader/load_batch.h"
#include "models/history_unroll.h"
#include "models/pretrained.h"
#include "predict/predict.h"
#include "train/method_rules.h"

namespace dtcl::train {

losses::CriterionOptions criterion_options(const ExperimentConfig& cfg) {
  losses::CriterionOptions co;
  co.loss = cfg.loss;
  co.range = Range2d::from_pc_range(cfg.data.pc_range);
  co.num_classes = static_cast<int64_t>(cfg.data.classes.size());
  co.num_queries = cfg.model.num_queries;
  co.num_queries_o2m = cfg.model.hybrid.num_queries;
  return co;
}

models::ForwardOptions training_forward_options(const ExperimentConfig& cfg) {
  models::ForwardOptions fo;
  fo.autocast_backbone = (cfg.train.amp && cfg.train.amp_scope == AmpScope::kBackboneNeck) ||
                         cfg.train.precision == TrainPrecision::kBf16;
  fo.conv_algorithm = cfg.train.conv_algorithm == TrainConvAlgorithm::kWinograd
                          ? ops::ConvAlgorithm::kWinograd
                          : ops::ConvAlgorithm::kDirect;
  return fo;
}

MapTask::MapTask(const ExperimentConfig& cfg, const c10::Device& device, MapTaskOptions opts)
    : cfg_(cfg),
      device_(device),
      opts_(std::move(opts)),
      ahead_([this](const BatchRequest& r) { return build_batch(r); }) {
  if (cfg_.train.precision == TrainPrecision::kBf16) {
    DTCL_CHECK(device_.is_cpu(), ErrorKind::kUsage, "train.precision",
               "bf16 is the CPU's mixed precision; on CUDA use train.amp");
    require_cpu_bf16("train.precision");
  }
  train_ds_ = data::make_dataset(cfg_.data, cfg_.data.train_split);
  DTCL_CHECK(train_ds_->size() > 0, ErrorKind::kData, cfg_.data.root, "training split '",
             cfg_.data.train_split, "' has no samples");
  model_ = models::build_model(cfg_.model, data::model_data_spec(cfg_.data));
  if (opts_.load_pretrained) {
    models::load_pretrained_backbone(*model_->backbone, cfg_.model.backbone.pretrained);
  }
  model_->to(device_);
  criterion_ = std::make_unique<losses::Criterion>(criterion_options(cfg_));
  if (!opts_.record_dir.empty()) {
    recorder_ = std::make_unique<StepRecorder>(opts_.record_dir, cfg_, opts_.config_hash);
    criterion_->set_recording(true);
  }
  dataset_hash_ = predict::split_hash(train_ds_->name(), {std::to_string(train_ds_->size())});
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
  lo.skip_empty_gt = cfg_.data.filter_empty_gt;
  const std::vector<size_t> indices(request.indices.begin(), request.indices.end());
  return data::load_batch(*train_ds_, indices, cfg_.data, lo).batch;
}

std::vector<double> MapTask::load(const BatchRequest& request) {
  Staged st;
  st.batch = ahead_.get(request);
  // GridMask draws per micro-batch from (seed, epoch, its first sample), so
  // a resumed run masks as the run it continues.
  st.augment_seed =
      mix_seed(data::epoch_seed(static_cast<uint64_t>(cfg_.seed), request.epoch),
               request.indices.empty() ? 0 : static_cast<uint64_t>(request.indices[0]));
  const auto counts = criterion_->count(st.batch).to_vector();
  batch_ = st.batch;
  staged_.push_back(std::move(st));
  ++loads_;
  return counts;
}

void MapTask::prefetch(const BatchRequest& request) { ahead_.prefetch(request); }

LossTerms MapTask::forward_loss(size_t micro, const StepCounts& counts) {
  DTCL_CHECK(micro < staged_.size(), ErrorKind::kRuntime, "train", "forward_loss of micro-batch ",
             micro, " but ", staged_.size(), " are loaded");
  batch_ = data::to_device(staged_[micro].batch, device_);
  const auto norm = losses::StepNormalisers::of_step(
      losses::NormaliserCounts::from_vector(counts.local),
      losses::NormaliserCounts::from_vector(counts.global), counts.world_size);
  models::ForwardOptions fo = training_forward_options(cfg_);
  fo.augment_seed = staged_[micro].augment_seed;
  fo.keep_backbone_input = recorder_ != nullptr;
  // The step record is replayed against reference code: its step runs the
  // direct convolutions that code runs (Winograd rounds differently, ~1e-6).
  if (recorder_ != nullptr) fo.conv_algorithm = ops::ConvAlgorithm::kDirect;
  std::vector<models::MapPredictions> hist;
  const bool want_history = losses_read_history(cfg_);
  const models::MapPredictions pred =
      models::forward_with_history(model_, batch_, want_history ? &hist : nullptr, fo);
  // A non-finite term stays in the terms; the trainer's guard names it,
  // skips the step and stops after too many.
  losses::CriterionOutput out = (*criterion_)(pred, hist, batch_, norm);
  if (recorder_ != nullptr) recorder_->add_forward(batch_, pred, hist, out);
  return std::move(out.losses);
}

void MapTask::after_backward() {
  if (recorder_ != nullptr) recorder_->add_gradients(*model_);
}

void MapTask::after_step(const std::vector<std::string>& term_names,
                         const std::vector<double>& terms, double total) {
  if (recorder_ == nullptr) return;
  recorder_->finish(term_names, terms, total);
  criterion_->set_recording(false);
  log::info("step record written to ", recorder_->dir(), " (", recorder_->num_samples(),
            " samples)");
  recorder_.reset();
}

nlohmann::json MapTask::evaluate(Distributed& dist) {
  if (!val_ds_) val_ds_ = data::make_dataset(cfg_.data, cfg_.data.val_split);
  const predict::SplitPredictions p =
      predict::predict_split(model_, *val_ds_, cfg_.data, device_, opts_.max_eval_samples);
  const eval::EvalResult r = predict::evaluate_predictions(p, cfg_.data, cfg_.eval);
  nlohmann::json j = predict::eval_summary(r, p.fps());
  j["num_samples"] = r.num_samples;
  ++evals_;
  if (!opts_.results_dir.empty() && dist.is_main()) {
    io::make_dirs(opts_.results_dir);
    const std::string vh = predict::split_hash(val_ds_->name(), p.tokens);
    const std::string name = "in-training evaluation " + std::to_string(evals_);
    predict::write_results_json(opts_.results_dir + "/results_latest.json", p, cfg_.data.classes,
                                opts_.config_hash, vh, name);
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
