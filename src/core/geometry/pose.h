// Rigid transforms between the frames the datasets use.
//
// Frames (all right-handed, metres):
//   global / city  — the map frame of a dataset log.
//   ego            — the vehicle body frame at a timestamp
//                    (nuScenes: x forward, y left, z up; AV2 the same).
//   lidar          — nuScenes LIDAR_TOP: x right, y forward, z up; the model
//                    frame on nuScenes (spec decision 1).
//   cam            — OpenCV camera: x right, y down, z forward.
//   img            — pixels after intrinsics (u right, v down).
//
// A transform named a2b maps coordinates in frame a into frame b:
//   p_b = a2b * p_a.  Composition: a2c = b2c * a2b.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>

namespace dtcl {

/// A rigid SE(3) transform a2b (rotation then translation).
struct Pose3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  /// From a (w, x, y, z) quaternion and a translation. The quaternion is
  /// normalised; a zero or non-finite quaternion throws dtcl::Error(kData)
  /// naming `where` (a file or token).
  static Pose3 from_wxyz(const std::array<double, 4>& wxyz, const std::array<double, 3>& t,
                         const std::string& where = "");
  static Pose3 from_matrix(const Eigen::Matrix4d& m);

  Eigen::Matrix4d matrix() const;
  Pose3 inverse() const;
  Pose3 operator*(const Pose3& other) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const;
  /// Yaw (rotation about z) in radians, in (-pi, pi].
  double yaw() const;
};

/// A planar rigid transform: rotation by `theta` (radians) then translation.
struct Pose2 {
  double theta = 0.0;
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();

  /// The SE(2) part of an SE(3) transform: yaw and x/y translation.
  static Pose2 from_pose3(const Pose3& p);
  Eigen::Matrix3d matrix() const;
  Pose2 inverse() const;
  Pose2 operator*(const Pose2& other) const;
  Eigen::Vector2d operator*(const Eigen::Vector2d& p) const;
};

}  // namespace dtcl
