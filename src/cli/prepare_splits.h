// The per-split work of `dtcl prepare`, shared with `dtcl demo` (which
// prepares the world it trains on, so training reads the GT from the cache
// instead of extracting it from the map at every step).
//
//   prepare_splits(cfg.data, {"train", "val"}, PrepareMode::kKeepReady);
#pragma once

#include <string>
#include <vector>

#include "data/data_config.h"

namespace dtcl::cli {

enum class PrepareMode {
  kKeepReady,        ///< skip ready caches; a stale or partial one is an error
  kReplaceOutdated,  ///< skip ready caches; rebuild stale or partial ones
  kRebuild,          ///< rebuild every cache (--force)
};

/// Builds the prepare cache (data/prepare_cache.h) of each split and prints
/// one line per split: "<split>: cache up to date (DIR, key K)" or the
/// sample and per-class instance counts, the time and the directory.
/// kKeepReady throws dtcl::Error(kData, DIR, ...) for a stale or partial
/// cache, naming --force.
void prepare_splits(data::DataConfig cfg, const std::vector<std::string>& splits, PrepareMode mode);

}  // namespace dtcl::cli
