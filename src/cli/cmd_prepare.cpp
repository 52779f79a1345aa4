#include <string>
#include <vector>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/prepare_splits.h"
#include "train/experiment_config.h"

namespace dtcl::cli {

int run_prepare(const Args& args) {
  ArgParser p("prepare",
              "Build the cached per-split index (samples, calibration, GT) of a dataset.");
  p.positional("CONFIG", "config file");
  p.option("--split", "NAME", "split to prepare (default: train and val)");
  p.flag("--force", "rebuild even if a matching cache exists");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  const data::DataConfig& cfg = rc.config.data;
  std::vector<std::string> splits;
  if (p.has("--split"))
    splits.push_back(p.get("--split"));
  else
    splits = {cfg.train_split, cfg.val_split};
  prepare_splits(cfg, splits, p.has("--force") ? PrepareMode::kRebuild : PrepareMode::kKeepReady);
  return 0;
}

}  // namespace dtcl::cli
