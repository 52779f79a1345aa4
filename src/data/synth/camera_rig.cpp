#include "data/synth/camera_rig.h"

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"

namespace dtcl::data::synth {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct CamSpec {
  const char* channel;
  double f, cx, cy;       // at 1600×900
  double tx, ty, tz;      // metres, ego frame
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
  for (const auto& c : kSpecs) {
    RigCamera cam;
    cam.channel = c.channel;
    cam.width = w;
    cam.height = h;
    cam.K << c.f * s, 0, c.cx * s, 0, c.f * s, c.cy * s, 0, 0, 1;
    cam.cam2ego.rotation = Eigen::Quaterniond(camera_rotation(c.yaw_deg * kDeg, 0.5 * kDeg));
    cam.cam2ego.rotation.normalize();
    cam.cam2ego.translation = Eigen::Vector3d(c.tx, c.ty, c.tz);
    cam.time_offset_s = c.time_offset_ms * 1e-3;
    rig.cameras.push_back(cam);
  }
  rig.lidar2ego.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(-90.0 * kDeg, Eigen::Vector3d::UnitZ()));
  rig.lidar2ego.translation = Eigen::Vector3d(0.943713, 0.0, 1.84023);
  return rig;
}

}  // namespace dtcl::data::synth
