// The dataset interface every reader implements (nuScenes, Argoverse 2) and
// the factory that picks one from the `data:` config section.
//
//   auto ds = dtcl::data::make_dataset(cfg.data, "val");
//   for (size_t i = 0; i < ds->size(); ++i) {
//     data::Sample s = ds->sample(i);   // metadata + vector GT, no pixels
//   }
//
// Images, depth and rasters are produced from a Sample by data/pipeline and
// batched by data/loader (DataLoader).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "data/data_config.h"
#include "data/sample.h"

namespace dtcl::data {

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
};

/// The reader for `cfg.dataset` on `split` (a split name of the splits
/// file, e.g. train / val / test / mini_train / mini_val).
std::unique_ptr<Dataset> make_dataset(const DataConfig& cfg, const std::string& split);

}  // namespace dtcl::data
