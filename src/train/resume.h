// Where a run starts: fresh, from the newest intact checkpoint of its work
// directory, or from a named checkpoint file.
//
//   ResumeFrom r = ResumeFrom::parse(flag);   // "" | "auto" | a path
//   const int64_t iter = resume_run(r, ckpts, model, opt, meta, true);
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>

#include "train/checkpoint.h"

namespace dtcl::train {

struct ResumeFrom {
  enum class Mode {
    kFresh,   ///< start at iteration 0
    kLatest,  ///< the newest intact checkpoint of the work dir, fresh if none
    kFile,    ///< `path`
  };
  Mode mode = Mode::kFresh;
  std::string path;  ///< kFile only

  static ResumeFrom fresh() { return {}; }
  static ResumeFrom latest() { return {Mode::kLatest, ""}; }
  static ResumeFrom file(std::string p) { return {Mode::kFile, std::move(p)}; }
  /// The `--resume` flag's forms: "" (fresh), "auto" (latest) or a path.
  static ResumeFrom parse(const std::string& flag);
};

/// train.load_from: copies the weights of checkpoint `path` that match the
/// model by name and shape (a fresh optimiser and schedule follow), and
/// names every missing, unexpected or mismatched key in a warning (on
/// `is_main`). Throws dtcl::Error(kData, path) when no tensor matches.
void load_from(const std::string& path, torch::nn::Module& model, bool is_main);

/// Loads the checkpoint `from` names into `model` and `opt` (may be null) and
/// returns the iteration to continue from (0 when starting fresh). `meta`
/// holds this run's config / dataset hashes on entry; a checkpoint written
/// with others is warned about (on `is_main`), and its evaluation record and
/// best mAP are copied into `meta`. kLatest needs `ckpts` (null: fresh) and
/// skips damaged checkpoints, saying so.
int64_t resume_run(const ResumeFrom& from, const CheckpointManager* ckpts, torch::nn::Module& model,
                   torch::optim::Optimizer* opt, CheckpointMeta& meta, bool is_main);

}  // namespace dtcl::train
