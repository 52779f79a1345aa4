// How many cameras a dataset config feeds the model: the configured list, or
// the dataset's full rig (nuScenes 6, Argoverse 2 the 7 ring cameras).
//
//   const int64_t cams = data::num_cameras(cfg.data);   // e.g. the camera embeddings
#pragma once

#include <cstdint>

#include "data/data_config.h"

namespace dtcl::data {

/// Cameras of the full rig of `kind`: 6 for nuScenes, 7 (the ring cameras)
/// for Argoverse 2.
inline int64_t default_num_cameras(DatasetKind kind) {
  return kind == DatasetKind::kArgoverse2 ? 7 : 6;
}

/// data.cameras.size() when the list is set, else default_num_cameras(data.dataset).
inline int64_t num_cameras(const DataConfig& data) {
  return data.cameras.empty() ? default_num_cameras(data.dataset)
                              : static_cast<int64_t>(data.cameras.size());
}

}  // namespace dtcl::data
