#include "core/geometry/pose.h"

#include <cmath>

#include "core/error.h"

namespace dtcl {

Pose3 Pose3::from_wxyz(const std::array<double, 4>& q, const std::array<double, 3>& t,
                       const std::string& where) {
  const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  DTCL_CHECK(std::isfinite(n2) && n2 > 1e-12, ErrorKind::kData, where,
             "invalid rotation quaternion (w, x, y, z) = (", q[0], ", ", q[1], ", ", q[2], ", ",
             q[3], "): expected a finite non-zero quaternion");
  DTCL_CHECK(std::isfinite(t[0]) && std::isfinite(t[1]) && std::isfinite(t[2]), ErrorKind::kData,
             where, "non-finite translation");
  Pose3 p;
  p.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  p.translation = Eigen::Vector3d(t[0], t[1], t[2]);
  return p;
}

Pose3 Pose3::from_matrix(const Eigen::Matrix4d& m) {
  Pose3 p;
  p.rotation = Eigen::Quaterniond(Eigen::Matrix3d(m.block<3, 3>(0, 0))).normalized();
  p.translation = m.block<3, 1>(0, 3);
  return p;
}

Eigen::Matrix4d Pose3::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = rotation.toRotationMatrix();
  m.block<3, 1>(0, 3) = translation;
  return m;
}

Pose3 Pose3::inverse() const {
  Pose3 p;
  p.rotation = rotation.conjugate();
  p.translation = -(p.rotation * translation);
  return p;
}

Pose3 Pose3::operator*(const Pose3& o) const {
  Pose3 p;
  p.rotation = (rotation * o.rotation).normalized();
  p.translation = rotation * o.translation + translation;
  return p;
}

Eigen::Vector3d Pose3::operator*(const Eigen::Vector3d& v) const {
  return rotation * v + translation;
}

double Pose3::yaw() const {
  const Eigen::Matrix3d r = rotation.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

Pose2 Pose2::from_pose3(const Pose3& p) {
  Pose2 q;
  q.theta = p.yaw();
  q.translation = p.translation.head<2>();
  return q;
}

Eigen::Matrix3d Pose2::matrix() const {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  const double c = std::cos(theta), s = std::sin(theta);
  m(0, 0) = c;
  m(0, 1) = -s;
  m(1, 0) = s;
  m(1, 1) = c;
  m(0, 2) = translation.x();
  m(1, 2) = translation.y();
  return m;
}

Pose2 Pose2::inverse() const {
  Pose2 q;
  q.theta = -theta;
  const double c = std::cos(theta), s = std::sin(theta);
  q.translation = Eigen::Vector2d(-(c * translation.x() + s * translation.y()),
                                  -(-s * translation.x() + c * translation.y()));
  return q;
}

Pose2 Pose2::operator*(const Pose2& o) const {
  Pose2 q;
  q.theta = std::remainder(theta + o.theta, 2.0 * M_PI);
  q.translation = (*this) * o.translation;
  return q;
}

Eigen::Vector2d Pose2::operator*(const Eigen::Vector2d& p) const {
  const double c = std::cos(theta), s = std::sin(theta);
  return Eigen::Vector2d(c * p.x() - s * p.y() + translation.x(),
                         s * p.x() + c * p.y() + translation.y());
}

}  // namespace dtcl
