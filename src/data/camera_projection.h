// The projection of a camera from the model frame to its original-resolution
// pixels, as every reader (nuScenes, Argoverse 2, calibration JSON) builds
// it (MapTR's lidar2img / ego2img before the resize):
//
//   c.model2img = model2img(c.intrinsics, c.cam2model);
//   // pixel (u, v) = (p[0] / p[2], p[1] / p[2]) for p = c.model2img * [x y z 1]
#pragma once

#include <Eigen/Core>

#include "core/geometry/pose.h"

namespace dtcl::data {

/// [K 0; 0 1] · cam2model⁻¹ (4×4): model-frame points (metres, homogeneous)
/// → homogeneous pixels of the original image; K is the 3×3 intrinsics at
/// that resolution.
Eigen::Matrix4d model2img(const Eigen::Matrix3d& intrinsics, const Pose3& cam2model);

}  // namespace dtcl::data
