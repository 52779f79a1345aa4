#include "data/loader/load_batch.h"

#include <string>

#include "core/error.h"
#include "core/log.h"
#include "data/loader/collate.h"

namespace dtcl::data {
namespace {

/// Sample `i` into *out if it loads, collates on its own and (with
/// skip_empty_gt) has ground truth; else false and the reason in *why
/// ("" for a sample without ground truth).
bool usable(const Dataset& ds, size_t i, const DataConfig& cfg, const LoadOptions& opt, Sample* out,
            std::string* why) {
  try {
    Sample s = ds.sample(i);
    if (opt.skip_empty_gt && s.gt.empty()) {
      why->clear();
      return false;
    }
    collate({s}, {i}, cfg, opt.training, opt.epoch_seed);
    *out = std::move(s);
    return true;
  } catch (const Error& e) {
    if (!cfg.skip_bad_samples) throw;
    *why = e.what();
    return false;
  }
}

}  // namespace

LoadedBatch load_batch(const Dataset& ds, const std::vector<size_t>& indices, const DataConfig& cfg,
                       const LoadOptions& opt) {
  LoadedBatch out;
  std::vector<Sample> samples;
  std::vector<size_t> ids;
  samples.reserve(indices.size());
  // Fast path: every sample loads and the batch collates in one go.
  try {
    bool empty_gt = false;
    for (size_t i : indices) {
      Sample s = ds.sample(i);
      if (opt.skip_empty_gt && s.gt.empty()) {
        empty_gt = true;
        continue;
      }
      samples.push_back(std::move(s));
      ids.push_back(i);
    }
    if (!empty_gt || opt.skip_action == SkipAction::kDrop) {
      out.skipped = static_cast<int64_t>(indices.size() - samples.size());
      if (!samples.empty()) out.batch = collate(samples, ids, cfg, opt.training, opt.epoch_seed);
      return out;
    }
  } catch (const Error& e) {
    if (!cfg.skip_bad_samples) {
      throw Error(e.kind(), e.where(),
                  e.message() + " (set data.skip_bad_samples: true to skip such samples)");
    }
  }
  // Slow path, only after a failure or a sample to replace: one by one.
  samples.clear();
  ids.clear();
  const size_t n = ds.size();
  for (size_t i : indices) {
    size_t j = i;
    Sample s;
    std::string why;
    size_t tries = 0;
    bool ok = usable(ds, j, cfg, opt, &s, &why);
    if (!ok) ++out.skipped;
    while (!ok && opt.skip_action == SkipAction::kReplace) {
      DTCL_CHECK(++tries < n, ErrorKind::kData, cfg.root, "data.skip_bad_samples: none of the ", n,
                 " samples of ", ds.name(), " loads; the last error: ", why);
      const size_t next = (j + 1) % n;
      if (!why.empty())
        log::warn("data.skip_bad_samples: skipping sample ", j, " (", why, "); using sample ", next,
                  " in its place");
      j = next;
      ok = usable(ds, j, cfg, opt, &s, &why);
    }
    if (!ok) {
      if (!why.empty()) log::warn("data.skip_bad_samples: skipping sample ", j, " (", why, ")");
      continue;
    }
    samples.push_back(std::move(s));
    ids.push_back(j);
  }
  if (!samples.empty()) out.batch = collate(samples, ids, cfg, opt.training, opt.epoch_seed);
  return out;
}

}  // namespace dtcl::data
