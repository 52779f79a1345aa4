#include "data/camera_projection.h"

namespace dtcl::data {

Eigen::Matrix4d model2img(const Eigen::Matrix3d& intrinsics, const Pose3& cam2model) {
  Eigen::Matrix4d k4 = Eigen::Matrix4d::Identity();
  k4.topLeftCorner<3, 3>() = intrinsics;
  return k4 * cam2model.inverse().matrix();
}

}  // namespace dtcl::data
