// The order a split is streamed in (predict/stream.h): scene by scene, and
// inside a scene the frames in timestamp order, as a model that carries
// state from frame to frame runs on a drive.
//
//   std::vector<StreamKey> keys = {{"scene-2", 10}, {"scene-1", 5}, {"scene-2", 0}};
//   std::vector<size_t> order = stream_order(keys);   // {2, 0, 1}
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dtcl::predict {

/// Where a sample lies in time: its scene and its timestamp.
struct StreamKey {
  std::string scene;
  int64_t timestamp_us = 0;  ///< microseconds
};

/// Indices into `keys` in streaming order: scenes in the order of their
/// first sample in `keys` (the dataset's scene order), inside a scene by
/// ascending timestamp; equal timestamps keep their input order.
std::vector<size_t> stream_order(const std::vector<StreamKey>& keys);

}  // namespace dtcl::predict
