// The `dtcl prepare` cache: a split's sample list and vector GT, stored
// under `<cache_dir>/<dataset>-<split>/` and keyed by a hash of everything
// that shapes it (dataset, version, split and its scenes, range, classes,
// point count, the table files' sizes and kCacheCodeVersion).
//
//   PrepareCache c(cfg, "val");
//   c.status();      // kMissing / kReady / kStale / kPartial
//   c.write(gts);    // index.json, then manifest.json last (atomic)
//   auto gts = c.read();  // refuses a stale or partial cache with a message
//
// A dataset whose cache directory exists uses it only when the key matches
// and the manifest says complete; otherwise it refuses (dtcl::Error naming
// the directory and the command that rebuilds it) — never silently reused.
#pragma once

#include <string>
#include <vector>

#include "data/data_config.h"
#include "data/nuscenes/gt_export.h"

namespace dtcl::data {

/// Bump when the GT extraction changes what it produces.
constexpr int kCacheCodeVersion = 1;

class PrepareCache {
 public:
  enum class Status { kMissing, kReady, kStale, kPartial };

  PrepareCache(const DataConfig& cfg, const std::string& split);

  const std::string& dir() const { return dir_; }
  const std::string& key() const { return key_; }
  Status status() const;
  /// Writes the index (samples in order, their GT) and then the manifest.
  void write(const std::vector<SampleGt>& gts) const;
  /// Reads a ready cache; throws dtcl::Error(kData, dir, ...) when it is
  /// missing, stale (naming both keys) or partial.
  std::vector<SampleGt> read() const;

 private:
  std::string dir_, key_;
};

}  // namespace dtcl::data
