// The sensor rig of the synthetic ego vehicle: 6 surround cameras in
// nuScenes order with nuScenes-like intrinsics and extrinsics, and LIDAR_TOP
// (x right, y forward, z up; 0.94 m ahead of and 1.84 m above the ego
// origin, yawed -90°).
//
//   Rig rig = make_rig(SizePreset::kTiny);        // 384×216 per camera
//   const RigCamera& front = rig.cameras[0];       // CAM_FRONT
//   Eigen::Vector3d p_cam = front.cam2ego.inverse() * p_ego;
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/pose.h"

namespace dtcl::data::synth {

/// Image size presets: tiny 384×216, small 800×450, full 1600×900.
enum class SizePreset { kTiny, kSmall, kFull };

/// Parses "tiny" | "small" | "full"; throws dtcl::Error(kUsage, "--size").
SizePreset parse_size(const std::string& name);
const char* size_name(SizePreset s);

struct RigCamera {
  std::string channel;       ///< e.g. CAM_FRONT
  int width = 0, height = 0; ///< pixels
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< pinhole, pixel centres at integers
  Pose3 cam2ego;             ///< OpenCV camera frame (x right, y down, z forward) → ego
  double time_offset_s = 0;  ///< capture time relative to the key frame's lidar
};

struct Rig {
  std::vector<RigCamera> cameras;  ///< CAM_FRONT, _FRONT_RIGHT, _FRONT_LEFT, _BACK, _BACK_LEFT, _BACK_RIGHT
  Pose3 lidar2ego;
};

/// The rig for a size preset (intrinsics scaled from 1600×900).
Rig make_rig(SizePreset size);

/// Camera → ego rotation of a horizontal camera yawed by `yaw` (rad, 0 =
/// looking along ego +x, positive = to the left) and pitched down by `pitch`.
Eigen::Matrix3d camera_rotation(double yaw, double pitch);

}  // namespace dtcl::data::synth
