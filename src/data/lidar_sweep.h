// A key frame's LiDAR returns in its model frame, read in the format its
// dataset reader recorded (FrameInfo::lidar_format); used for the depth
// targets of LSS depth supervision (data.depth).
//
//   std::vector<pipeline::LidarPoint> pts = read_lidar_sweep(sample.current);
#pragma once

#include <vector>

#include "data/pipeline/lidar_depth.h"
#include "data/sample.h"

namespace dtcl::data {

/// The returns of `frame`'s sweep as x y z (model frame, m), intensity,
/// ring (0 where the format has none): nuScenes `.pcd.bin` (LIDAR_TOP =
/// model frame) or an Argoverse 2 `.feather` sweep (float16 x y z in the
/// ego frame = model frame). Throws dtcl::Error(kData, token) when the frame
/// has no sweep, and the format reader's error (naming the file) when the
/// file is missing or malformed.
std::vector<pipeline::LidarPoint> read_lidar_sweep(const FrameInfo& frame);

}  // namespace dtcl::data
