// MapTR's 18-value can_bus vector of one frame, in the absolute form MapTR's
// dataset puts into img_metas (datasets/nuscenes_map_dataset.py
// get_data_info), before detectors/maptr.py forward_test turns [0:3] and
// [17] into deltas to the previous frame:
//   [0:3]   ego2global translation (metres)
//   [3:7]   ego2global rotation quaternion (w, x, y, z)
//   [7:16]  CAN-bus signals: accel, rotation_rate, vel of the CAN-bus
//           expansion's `pose` message (nuscenes/can_bus_expansion.h), 0 when
//           there are none
//   [16]    patch angle (ego yaw) in radians, in [0, 2π)
//   [17]    patch angle in degrees, in [0, 360)
//
//   std::array<double, 18> v = maptr_can_bus(frame.ego2global, signals);
#pragma once

#include <array>

#include "core/geometry/pose.h"

namespace dtcl::data {

/// The 9 CAN-bus signals at can_bus[7:16].
using CanSignals = std::array<double, 9>;
/// MapTR's absolute can_bus vector (layout above).
using CanBusVector = std::array<double, 18>;

/// The ego yaw in radians wrapped to [0, 2π) (MapTR's patch angle).
double patch_angle_rad(const Pose3& ego2global);

/// The absolute can_bus of a frame at pose `ego2global` with CAN signals
/// `signals` (all 18 entries; no deltas).
CanBusVector maptr_can_bus(const Pose3& ego2global, const CanSignals& signals);

}  // namespace dtcl::data
