// The factory of dataset readers: the reader the `data:` section names
// (nuScenes or Argoverse 2), with its `dtcl prepare` cache attached.
//
//   std::unique_ptr<data::Dataset> ds = data::make_dataset(cfg.data, "val");
#pragma once

#include <memory>
#include <string>

#include "data/data_config.h"
#include "data/dataset.h"

namespace dtcl::data {

/// The reader for `cfg.dataset` on `split` (a split name of the splits
/// file, e.g. train / val / test / mini_train / mini_val). With `use_cache`,
/// a `dtcl prepare` cache of the split supplies the GT when its key
/// matches; a stale or partial one is refused (dtcl::Error naming the
/// directory and the command that rebuilds it); without one the GT is
/// computed on the fly.
std::unique_ptr<Dataset> make_dataset(const DataConfig& cfg, const std::string& split,
                                      bool use_cache = true);

}  // namespace dtcl::data
