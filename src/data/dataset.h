// The dataset interface every reader implements (nuScenes, Argoverse 2);
// data/dataset_factory.h picks one from the `data:` config section.
//
//   auto ds = dtcl::data::make_dataset(cfg.data, "val");
//   for (size_t i = 0; i < ds->size(); ++i) {
//     data::Sample s = ds->sample(i);   // metadata + vector GT, no pixels
//   }
//
// Images, depth and rasters are produced from a Sample by data/pipeline and
// batched by data/loader (DataLoader). make_dataset attaches a matching
// `dtcl prepare` cache (data/prepare_cache.h) to either reader: the frames'
// GT then comes from the cache (set_gt_cache / cached_gt).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "data/data_config.h"
#include "data/sample.h"

namespace dtcl::data {

/// Vector GT by frame token (a prepare cache's contents).
using GtByToken = std::unordered_map<std::string, std::vector<MapInstance>>;

class Dataset {
 public:
  virtual ~Dataset() = default;
  /// e.g. "nuscenes:v1.0-trainval:val".
  virtual std::string name() const = 0;
  /// Number of samples (key frames) in the split.
  virtual size_t size() const = 0;
  /// Sample i (0 <= i < size()): frame metadata, history frames (as many as
  /// the config's history_frames) with their motion, and the vector GT of
  /// the current and history frames. Thread-safe; throws dtcl::Error(kData)
  /// naming the file or token on bad data, std::out_of_range for bad i.
  virtual Sample sample(size_t i) const = 0;
  /// Class names in label order (the config's `classes`).
  virtual const std::vector<std::string>& class_names() const = 0;
  /// Model-frame range [xmin, ymin, xmax, ymax] (metres).
  virtual std::vector<double> range() const = 0;
  /// Token of sample i's current frame (FrameInfo::token), without its GT.
  virtual std::string sample_token(size_t i) const = 0;

  /// From now on the GT of a frame whose token is in `gt` is taken from
  /// it instead of being computed (the caller checked it matches).
  void set_gt_cache(std::shared_ptr<const GtByToken> gt) { gt_cache_ = std::move(gt); }
  /// True when a prepare cache supplies the GT.
  bool cached() const { return gt_cache_ != nullptr; }

 protected:
  /// The cached GT of frame `token`, or null.
  const std::vector<MapInstance>* cached_gt(const std::string& token) const {
    if (!gt_cache_) return nullptr;
    auto it = gt_cache_->find(token);
    return it == gt_cache_->end() ? nullptr : &it->second;
  }

 private:
  std::shared_ptr<const GtByToken> gt_cache_;
};

}  // namespace dtcl::data
