// ExperimentConfig — the whole resolved config of a run: one section per
// layer. Loaded once by the CLI (with `_base_` and `--set`), validated,
// printed, written to the work directory and embedded in every checkpoint
// and output file with its hash.
//
//   auto cfg = dtcl::train::load_experiment("configs/dtcl_b_nusc.yaml", {"train.epochs=2"});
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/schema.h"
#include "data/data_config.h"
#include "eval/eval_config.h"
#include "losses/loss_config.h"
#include "models/model_config.h"
#include "train/train_config.h"

namespace dtcl::train {

struct ExperimentConfig {
  std::string name = "experiment";
  int64_t seed = 0;
  data::DataConfig data;
  models::ModelConfig model;
  losses::LossConfig loss;
  TrainConfig train;
  eval::EvalConfig eval;

  template <class V>
  void visit(V& v) {
    v("name", name, "run name");
    v("seed", seed, "global random seed");
    v("data", data, "dataset");
    v("model", model, "model");
    v("loss", loss, "losses");
    v("train", train, "training");
    v("eval", eval, "evaluation");
  }
  /// The whole-config checks: at least one class, then the method rules
  /// (train/method_rules.h; defined in method_rules.cpp).
  void validate(const config::Key& k) const;
};

/// A loaded config with its canonical YAML text and hash.
struct ResolvedConfig {
  ExperimentConfig config;
  std::string source_file;
  std::vector<std::string> overrides;
  std::string yaml;  ///< every key, defaults included
  std::string hash;  ///< config::config_hash(yaml)
};

/// Loads, overrides, validates and resolves a config file.
ResolvedConfig load_experiment(const std::string& file,
                               const std::vector<std::string>& overrides = {});

/// Writes `resolved_config.yaml` (with a header naming source, overrides and
/// hash) into `dir` atomically.
void write_resolved(const ResolvedConfig& rc, const std::string& dir);

}  // namespace dtcl::train
