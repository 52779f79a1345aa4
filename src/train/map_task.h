// The DTCLMapper training task (train/trainer.h's TrainTask): the model of
// the config, the training split batched with data::collate on the indices
// the trainer chooses, the Criterion over the current frame (with gradient)
// and history[0] (same model, no-grad), and evaluation on the validation
// split with the Chamfer-AP evaluator.
//
//   TrainTask interface for run_training:
//     run_training(rc, opts, map_task_factory({work_dir + "/results", rc.hash}));
//
// evaluate() returns {"mAP", "AP": {class: AP}, "fps", "num_samples"} and,
// when MapTaskOptions::results_dir is set, writes the MapTR results JSON of
// the split there (results_latest.json, replaced at each evaluation) with the
// config hash, the dataset hash and the evaluation's number in meta.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "data/dataset.h"
#include "data/loader/batch_prefetch.h"
#include "losses/criterion.h"
#include "models/dtcl_mapper.h"
#include "train/experiment_config.h"
#include "train/run_training.h"
#include "train/step_record.h"
#include "train/trainer.h"

namespace dtcl::train {

/// The Criterion options of a config (the `loss:` section, data.pc_range,
/// the class count, the query counts).
losses::CriterionOptions criterion_options(const ExperimentConfig& cfg);

/// The training forward's options that come from the config (today the
/// backbone autocast: train.amp with amp_scope backbone_neck, or
/// train.precision bf16); the per-step fields stay default.
models::ForwardOptions training_forward_options(const ExperimentConfig& cfg);

struct MapTaskOptions {
  std::string results_dir;  ///< "" = write no results file
  std::string config_hash;
  /// Validation samples evaluated (0 = the whole split).
  int64_t max_eval_samples = 0;
  /// Load model.backbone.pretrained into the fresh model (off when the run
  /// resumes from a checkpoint, which holds every weight).
  bool load_pretrained = true;
  /// Record the first optimiser step into this directory (`--dump-step`,
  /// train/step_record.h); "" = no record.
  std::string record_dir;
};

class MapTask : public TrainTask {
 public:
  MapTask(const ExperimentConfig& cfg, const c10::Device& device, MapTaskOptions opts = {});

  torch::nn::Module& model() override { return *model_; }
  int64_t num_train_samples() const override;
  /// Uses the batch prefetch() built for the same indices, else builds it;
  /// keeps it (CPU) for forward_loss and returns its NormaliserCounts.
  std::vector<double> load(const BatchRequest& request) override;
  /// Builds the batch of `request` on a background thread (one at a time).
  void prefetch(const BatchRequest& request) override;
  void begin_step() override { staged_.clear(); }
  LossTerms forward_loss(size_t micro, const StepCounts& counts) override;
  void after_backward() override;
  void after_step(const std::vector<std::string>& term_names, const std::vector<double>& terms,
                  double total) override;
  nlohmann::json evaluate(Distributed& dist) override;
  std::string dataset_hash() const override { return dataset_hash_; }

  models::DTCLMapper& mapper() { return model_; }
  /// The batch of the latest load (CPU) or forward_loss (on the device).
  const data::Batch& batch() const { return batch_; }
  losses::Criterion& criterion() { return *criterion_; }

 private:
  data::Batch build_batch(const BatchRequest& request) const;

  ExperimentConfig cfg_;
  c10::Device device_;
  MapTaskOptions opts_;
  models::DTCLMapper model_{nullptr};
  std::unique_ptr<data::Dataset> train_ds_;
  std::unique_ptr<data::Dataset> val_ds_;  ///< opened on the first evaluate()
  std::unique_ptr<losses::Criterion> criterion_;
  std::string dataset_hash_;
  /// The loaded micro-batches of the step (CPU) with their GridMask seeds.
  struct Staged {
    data::Batch batch;
    uint64_t augment_seed = 0;
  };
  std::vector<Staged> staged_;
  data::Batch batch_;
  std::unique_ptr<StepRecorder> recorder_;  ///< the first step's, with record_dir
  /// Builds the next batch (CPU tensors) in the background; declared after
  /// the dataset so a build in flight ends before the dataset goes.
  data::BatchPrefetch<BatchRequest> ahead_;
  int64_t loads_ = 0;
  int64_t evals_ = 0;
};

/// TaskFactory for run_training / run_ablation.
TaskFactory map_task_factory(MapTaskOptions opts);
/// The factory without results files.
std::unique_ptr<TrainTask> make_map_task(const ExperimentConfig& cfg, const c10::Device& device,
                                         Distributed& dist);

}  // namespace dtcl::train
