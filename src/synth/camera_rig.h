// The sensor rig of the synthetic ego vehicle: 6 surround cameras in
// nuScenes order with nuScenes-like intrinsics and extrinsics, and LIDAR_TOP
// (x right, y forward, z up; 0.94 m ahead of and 1.84 m above the ego
// origin, yawed -90°). make_av2_rig() is the Argoverse 2 variant: the 7 ring
// cameras (front centre portrait) and the roof lidar, whose sweeps are
// stored in the ego frame.
//
//   Rig rig = make_rig(SizePreset::kTiny);        // 384×216 per camera
//   Rig av2 = make_av2_rig(SizePreset::kTiny);    // 384×291, front centre 291×384
//   const RigCamera& front = rig.cameras[0];       // CAM_FRONT
//   Eigen::Vector3d p_cam = front.cam2ego.inverse() * p_ego;
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/pose.h"

namespace dtcl::synth {

/// Image size presets: tiny 384×216, small 800×450, full 1600×900.
enum class SizePreset { kTiny, kSmall, kFull };

/// Parses "tiny" | "small" | "full"; throws dtcl::Error(kUsage, "--size").
SizePreset parse_size(const std::string& name);
const char* size_name(SizePreset s);

struct RigCamera {
  std::string channel;                              ///< e.g. CAM_FRONT
  int width = 0, height = 0;                        ///< pixels
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< pinhole, pixel centres at integers
  Pose3 cam2ego;             ///< OpenCV camera frame (x right, y down, z forward) → ego
  double time_offset_s = 0;  ///< capture time relative to the key frame's lidar
};

struct Rig {
  /// nuScenes: CAM_FRONT, _FRONT_RIGHT, _FRONT_LEFT, _BACK, _BACK_LEFT,
  /// _BACK_RIGHT; AV2: the ring cameras in av2::ring_cameras() order.
  std::vector<RigCamera> cameras;
  Pose3 lidar2ego;
  std::string lidar_name = "LIDAR_TOP";
};

/// The nuScenes rig for a size preset (intrinsics scaled from 1600×900).
Rig make_rig(SizePreset size);

/// Scale of the AV2 rig against the 2048×1550 ring cameras: tiny 0.1875
/// (384×291), small 0.5 (1024×775), full 1.
double av2_scale(SizePreset size);

/// The Argoverse 2 rig: ring_front_center (portrait 1550×2048 at full
/// size), ring_front_right, ring_front_left, ring_rear_right,
/// ring_rear_left, ring_side_right, ring_side_left (2048×1550), scaled by
/// av2_scale(); AV2-like intrinsics and mounting; camera c fires 2·c ms
/// after the sweep. lidar2ego is the roof lidar ("up_lidar", no rotation).
Rig make_av2_rig(SizePreset size);

/// Azimuth steps of one LiDAR sweep: 360 (tiny), 720 (small), 1080 (full).
int lidar_azimuth_steps(SizePreset size);

/// Camera → ego rotation of a horizontal camera yawed by `yaw` (rad, 0 =
/// looking along ego +x, positive = to the left) and pitched down by `pitch`.
Eigen::Matrix3d camera_rotation(double yaw, double pitch);

}  // namespace dtcl::synth
