#include <algorithm>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "data/gt_export.h"
#include "data/nuscenes/nuscenes_dataset.h"
#include "data/prepare_cache.h"
#include "train/experiment_config.h"

namespace dtcl::cli {

int run_prepare(const Args& args) {
  ArgParser p("prepare", "Build the cached per-split index (samples, calibration, GT) of a dataset.");
  p.positional("CONFIG", "config file");
  p.option("--split", "NAME", "split to prepare (default: train and val)");
  p.flag("--force", "rebuild even if a matching cache exists");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  data::DataConfig cfg = rc.config.data;
  cfg.history_frames = 0;
  std::vector<std::string> splits;
  if (p.has("--split")) splits.push_back(p.get("--split"));
  else splits = {cfg.train_split, cfg.val_split};
  const bool force = p.has("--force");
  for (const std::string& split : splits) {
    data::PrepareCache cache(cfg, split);
    const auto st = cache.status();
    if (st == data::PrepareCache::Status::kReady && !force) {
      std::cout << split << ": cache up to date (" << cache.dir() << ", key " << cache.key() << ")\n";
      continue;
    }
    if (!force && st == data::PrepareCache::Status::kStale)
      DTCL_FAIL(ErrorKind::kData, cache.dir(),
                "a cache for another configuration exists; pass --force to replace it");
    if (!force && st == data::PrepareCache::Status::kPartial)
      DTCL_FAIL(ErrorKind::kData, cache.dir(),
                "a partial cache exists (interrupted?); pass --force to rebuild it");
    const auto ds = data::make_dataset(cfg, split, /*use_cache=*/false);
    Progress bar("prepare " + split, static_cast<int64_t>(ds->size()), "samples");
    const auto gts = data::collect_gt(*ds, std::max(1, cfg.num_workers), &bar);
    bar.finish();
    cache.write(gts);
    const auto counts = data::count_per_class(gts, ds->class_names().size());
    std::cout << split << ": " << gts.size() << " samples";
    for (size_t c = 0; c < counts.size(); ++c)
      std::cout << ", " << counts[c] << " " << ds->class_names()[c];
    std::cout << " in " << format_duration(bar.elapsed_seconds()) << " → " << cache.dir()
              << " (key " << cache.key() << ")\n";
  }
  return 0;
}

}  // namespace dtcl::cli
