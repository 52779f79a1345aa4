#include "cli/prepare_splits.h"

#include <algorithm>
#include <iostream>

#include "core/error.h"
#include "core/progress.h"
#include "data/dataset.h"
#include "data/dataset_factory.h"
#include "data/gt_export.h"
#include "data/prepare_cache.h"

namespace dtcl::cli {

void prepare_splits(data::DataConfig cfg, const std::vector<std::string>& splits,
                    PrepareMode mode) {
  cfg.history_frames = 0;
  for (const std::string& split : splits) {
    data::PrepareCache cache(cfg, split);
    const auto st = cache.status();
    if (st == data::PrepareCache::Status::kReady && mode != PrepareMode::kRebuild) {
      std::cout << split << ": cache up to date (" << cache.dir() << ", key " << cache.key()
                << ")\n";
      continue;
    }
    if (mode == PrepareMode::kKeepReady && st == data::PrepareCache::Status::kStale)
      DTCL_FAIL(ErrorKind::kData, cache.dir(),
                "a cache for another configuration exists; pass --force to replace it");
    if (mode == PrepareMode::kKeepReady && st == data::PrepareCache::Status::kPartial)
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
}

}  // namespace dtcl::cli
