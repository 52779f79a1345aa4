#include "synth/camera_rig.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "core/error.h"

namespace dtcl::synth {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct CamSpec {
  const char* channel;
  double f, cx, cy;   // at 1600×900
  double tx, ty, tz;  // metres, ego frame
  double yaw_deg;
  double time_offset_ms;  // nuScenes cameras fire as the lidar sweeps past them
};

// Numbers modelled on a nuScenes calibration (CAM_BACK has the wider lens).
constexpr CamSpec kSpecs[] = {
    {"CAM_FRONT", 1266.4, 816.3, 491.5, 1.70, 0.016, 1.51, 0.0, 12.0},
    {"CAM_FRONT_RIGHT", 1260.8, 807.9, 495.3, 1.55, -0.49, 1.49, -55.0, 20.0},
    {"CAM_FRONT_LEFT", 1272.6, 826.6, 479.8, 1.52, 0.49, 1.51, 55.0, 4.0},
    {"CAM_BACK", 809.2, 829.2, 481.8, 0.03, 0.01, 1.57, 180.0, 62.0},
    {"CAM_BACK_LEFT", 1256.7, 792.1, 492.8, 1.04, 0.81, 1.56, 110.0, 45.0},
    {"CAM_BACK_RIGHT", 1259.5, 807.3, 501.2, 1.07, -0.87, 1.55, -110.0, 79.0},
};

// Argoverse 2 ring cameras at 2048×1550 (front centre 1550×2048), modelled
// on an AV2 calibration: ~62° (front centre ~47°) horizontal field of view.
constexpr CamSpec kAv2Specs[] = {
    {"ring_front_center", 1773.0, 775.0, 1024.0, 1.63, 0.00, 1.40, 0.0, 0.0},
    {"ring_front_right", 1687.0, 1024.0, 775.0, 1.56, -0.27, 1.40, -45.0, 2.0},
    {"ring_front_left", 1687.0, 1024.0, 775.0, 1.56, 0.27, 1.40, 45.0, 4.0},
    {"ring_rear_right", 1687.0, 1024.0, 775.0, -0.05, -0.28, 1.42, -153.0, 6.0},
    {"ring_rear_left", 1687.0, 1024.0, 775.0, -0.05, 0.28, 1.42, 153.0, 8.0},
    {"ring_side_right", 1687.0, 1024.0, 775.0, 1.28, -0.50, 1.40, -99.0, 10.0},
    {"ring_side_left", 1687.0, 1024.0, 775.0, 1.28, 0.50, 1.40, 99.0, 12.0},
};

RigCamera make_camera(const CamSpec& c, int w, int h, double s) {
  RigCamera cam;
  cam.channel = c.channel;
  cam.width = w;
  cam.height = h;
  cam.K << c.f * s, 0, c.cx * s, 0, c.f * s, c.cy * s, 0, 0, 1;
  cam.cam2ego.rotation = Eigen::Quaterniond(camera_rotation(c.yaw_deg * kDeg, 0.5 * kDeg));
  cam.cam2ego.rotation.normalize();
  cam.cam2ego.translation = Eigen::Vector3d(c.tx, c.ty, c.tz);
  cam.time_offset_s = c.time_offset_ms * 1e-3;
  return cam;
}

}  // namespace

SizePreset parse_size(const std::string& name) {
  if (name == "tiny") return SizePreset::kTiny;
  if (name == "small") return SizePreset::kSmall;
  if (name == "full") return SizePreset::kFull;
  DTCL_FAIL(ErrorKind::kUsage, "--size", "expected tiny | small | full, got '", name, "'");
}

const char* size_name(SizePreset s) {
  switch (s) {
    case SizePreset::kTiny: return "tiny";
    case SizePreset::kSmall: return "small";
    case SizePreset::kFull: return "full";
  }
  return "?";
}

Eigen::Matrix3d camera_rotation(double yaw, double pitch) {
  // Columns: the camera axes expressed in the ego frame.
  const Eigen::Vector3d fwd(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                            -std::sin(pitch));
  const Eigen::Vector3d right(std::sin(yaw), -std::cos(yaw), 0.0);
  const Eigen::Vector3d down = fwd.cross(right);
  Eigen::Matrix3d R;
  R.col(0) = right;
  R.col(1) = down;
  R.col(2) = fwd;
  return R;
}

Rig make_rig(SizePreset size) {
  const int w = size == SizePreset::kTiny ? 384 : size == SizePreset::kSmall ? 800 : 1600;
  const int h = size == SizePreset::kTiny ? 216 : size == SizePreset::kSmall ? 450 : 900;
  const double s = w / 1600.0;
  Rig rig;
  for (const auto& c : kSpecs) rig.cameras.push_back(make_camera(c, w, h, s));
  rig.lidar2ego.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(-90.0 * kDeg, Eigen::Vector3d::UnitZ()));
  rig.lidar2ego.translation = Eigen::Vector3d(0.943713, 0.0, 1.84023);
  return rig;
}

double av2_scale(SizePreset size) {
  return size == SizePreset::kTiny ? 0.1875 : size == SizePreset::kSmall ? 0.5 : 1.0;
}

Rig make_av2_rig(SizePreset size) {
  const double s = av2_scale(size);
  const int wide = static_cast<int>(std::lround(2048 * s));
  const int narrow = static_cast<int>(std::lround(1550 * s));
  Rig rig;
  for (const auto& c : kAv2Specs) {
    const bool portrait = std::string(c.channel) == "ring_front_center";
    rig.cameras.push_back(make_camera(c, portrait ? narrow : wide, portrait ? wide : narrow, s));
  }
  rig.lidar2ego.translation = Eigen::Vector3d(1.35, 0.0, 1.95);
  rig.lidar_name = "up_lidar";
  return rig;
}

int lidar_azimuth_steps(SizePreset s) {
  return s == SizePreset::kTiny ? 360 : s == SizePreset::kSmall ? 720 : 1080;
}

}  // namespace dtcl::synth
