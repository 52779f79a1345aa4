#include "train/resume.h"

#include "core/error.h"
#include "core/log.h"

namespace dtcl::train {

ResumeFrom ResumeFrom::parse(const std::string& flag) {
  if (flag.empty()) return fresh();
  if (flag == "auto") return latest();
  return file(flag);
}

int64_t resume_run(const ResumeFrom& from, const CheckpointManager* ckpts, torch::nn::Module& model,
                   torch::optim::Optimizer* opt, CheckpointMeta& meta, bool is_main) {
  std::string path;
  if (from.mode == ResumeFrom::Mode::kLatest) {
    if (ckpts) {
      if (auto newest = ckpts->latest_intact(/*warn=*/is_main)) path = *newest;
    }
    if (path.empty() && is_main) log::info("resume auto: no checkpoint yet, starting fresh");
  } else if (from.mode == ResumeFrom::Mode::kFile) {
    path = from.path;
  }
  if (path.empty()) return 0;

  const CheckpointMeta loaded = load_checkpoint(path, model, opt);
  if (!loaded.config_hash.empty() && loaded.config_hash != meta.config_hash && is_main) {
    log::warn("resuming ", path, " written with config hash ", loaded.config_hash,
              ", this run's config hash is ", meta.config_hash);
  }
  if (!loaded.dataset_hash.empty() && loaded.dataset_hash != meta.dataset_hash && is_main) {
    log::warn("resuming ", path, " trained on dataset ", loaded.dataset_hash,
              ", this run's dataset is ", meta.dataset_hash);
  }
  meta.eval = loaded.eval;
  meta.best_map = loaded.best_map;
  if (is_main) log::info("resumed from ", path, " at iteration ", loaded.iter);
  return loaded.iter;
}

void load_from(const std::string& path, torch::nn::Module& model, bool is_main) {
  const PartialLoad r = load_weights_partial(path, model);
  DTCL_CHECK(r.copied > 0, ErrorKind::kData, path, "train.load_from: no tensor matches the model (",
             r.unexpected.size(), " tensors in the checkpoint, none of them the model's)");
  if (!is_main) return;
  log::info("load_from ", path, ": ", r.copied, " tensors copied; optimiser and schedule fresh");
  for (const auto& k : r.missing)
    log::warn("load_from ", path, ": missing key ", k, " (kept as initialised)");
  for (const auto& k : r.unexpected) log::warn("load_from ", path, ": unexpected key ", k);
  for (const auto& k : r.mismatched) log::warn("load_from ", path, ": size mismatch ", k);
}

}  // namespace dtcl::train
