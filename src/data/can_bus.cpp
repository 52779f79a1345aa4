#include "data/can_bus.h"

#include <cmath>

namespace dtcl::data {

double patch_angle_rad(const Pose3& ego2global) {
  double y = ego2global.yaw();
  if (y < 0) y += 2 * M_PI;
  return y;
}

CanBusVector maptr_can_bus(const Pose3& ego2global, const CanSignals& signals) {
  CanBusVector v{};
  for (int i = 0; i < 3; ++i) v[static_cast<size_t>(i)] = ego2global.translation[i];
  const Eigen::Quaterniond& q = ego2global.rotation;
  v[3] = q.w();
  v[4] = q.x();
  v[5] = q.y();
  v[6] = q.z();
  for (size_t i = 0; i < signals.size(); ++i) v[7 + i] = signals[i];
  v[16] = patch_angle_rad(ego2global);
  // MapTR: degrees from the unwrapped yaw, then wrapped.
  double deg = ego2global.yaw() / M_PI * 180.0;
  if (deg < 0) deg += 360.0;
  v[17] = deg;
  return v;
}

}  // namespace dtcl::data
