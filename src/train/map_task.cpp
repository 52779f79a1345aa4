#include "train/map_task.h"

#include <limits>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/log.h"
#include "data/loader/data_loader.h"
#include "train/inference.h"

namespace dtcl::train {

losses::CriterionOptions criterion_options(const ExperimentConfig& cfg) {
  losses::CriterionOptions co;
  co.loss = cfg.loss;
  const auto& pc = cfg.data.pc_range;
  co.range = {pc[0], pc[1], pc[2], pc[3]};
  co.num_classes = static_cast<int64_t>(cfg.data.classes.size());
  return co;
}

MapTask::MapTask(const ExperimentConfig& cfg, const c10::Device& device, MapTaskOptions opts)
    : cfg_(cfg), device_(device), opts_(std::move(opts)) {
  train_ds_ = data::make_dataset(cfg_.data, cfg_.data.train_split);
  DTCL_CHECK(train_ds_->size() > 0, ErrorKind::kData, cfg_.data.root,
             "training split '", cfg_.data.train_split, "' has no samples");
  model_ = models::build_model(cfg_.model, cfg_.data);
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

data::Batch MapTask::build_batch(const std::vector<int64_t>& indices) const {
  std::vector<data::Sample> samples;
  std::vector<size_t> ids;
  samples.reserve(indices.size());
  for (int64_t i : indices) {
    samples.push_back(train_ds_->sample(static_cast<size_t>(i)));
    ids.push_back(static_cast<size_t>(i));
  }
  // The per-sample augmentation is seeded by (seed, sample index), so a
  // resumed run draws the same augmentation for the same sample.
  return data::collate(samples, ids, cfg_.data, /*training=*/true,
                       static_cast<uint64_t>(cfg_.seed));
}

void MapTask::load(const std::vector<int64_t>& indices) {
  bool prefetched = false;
  data::Batch cpu;
  if (pending_.valid()) {
    // get() rethrows an error of the background build; a prefetch of other
    // indices is finished and dropped.
    cpu = pending_.get();
    prefetched = pending_indices_ == indices;
  }
  if (!prefetched) cpu = build_batch(indices);
  batch_ = batch_to(cpu, device_);
  ++loads_;
}

void MapTask::prefetch(const std::vector<int64_t>& indices) {
  if (pending_.valid()) pending_.wait();
  pending_indices_ = indices;
  pending_ = std::async(std::launch::async, [this, indices] { return build_batch(indices); });
}

LossTerms MapTask::forward_loss(Distributed& dist) {
  DTCL_CHECK(batch_.batch_size() > 0, ErrorKind::kRuntime, "train", "forward_loss before load");
  dist_ = &dist;
  models::MapPredictions hist;
  const models::MapPredictions pred = forward_with_history(model_, batch_, &hist);
  const bool has_hist = hist.cls_logits.defined();
  LossTerms out;
  try {
    losses::LossTerms t = (*criterion_)(pred, has_hist ? &hist : nullptr, batch_);
    out.total = t.total;
    t.for_each([&](const std::string& name, const at::Tensor& v) {
      out.terms.emplace_back(name, v.detach());
    });
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::kRuntime) throw;
    // A non-finite term: hand the trainer a NaN term of that name so its
    // guard skips the step (and stops after too many).
    const at::Tensor nan = torch::full({}, std::numeric_limits<float>::quiet_NaN(),
                                       torch::TensorOptions().device(device_));
    out.total = nan;
    out.terms.emplace_back(e.where().empty() ? "loss" : e.where(), nan);
  }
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
