// Ray-cast rendering of the synthetic world: camera images and LIDAR_TOP
// sweeps from the same geometry (ground plane z = 0 painted by GroundPaint,
// vehicles as 3-D boxes), so the images, the depth targets and the map
// agree.
//
// Each camera pixel (u, v) — pixel centres at integer coordinates, as the
// pinhole K projects — casts the ray K⁻¹(u, v, 1) from the camera centre;
// the nearest hit among the ground and the boxes is shaded (textured
// albedo, sun and sky light, vehicle shadows, haze), then exposure,
// vignetting, gamma and sensor noise are applied. The noise and textures
// are hashes of (scene seed, frame, camera, pixel), so an image does not
// depend on which thread rendered it.
//
//   std::vector<Box> boxes = boxes_at(world, scene, t);
//   cv::Mat bgr = render_camera(paint, scene, cam, cam2global, boxes, frame, cam_index);
//   std::vector<float> pts = sample_lidar(paint, lidar2global, boxes, 1080, seed);
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/pose.h"
#include "synth/camera_rig.h"
#include "synth/ground_paint.h"
#include "synth/scene_plan.h"

namespace dtcl::synth {

/// A vehicle at one instant: footprint centre (global x, y), yaw (rad),
/// size (m), body colour (linear RGB).
struct Box {
  Vec2 centre = Vec2::Zero();
  double yaw = 0;
  double length = 4.5, width = 1.9, height = 1.6;
  Eigen::Vector3f colour{0.5f, 0.5f, 0.5f};
};

/// The scene's vehicles at time t (seconds after the first key frame).
std::vector<Box> boxes_at(const World& world, const ScenePlan& scene, double t);

/// Renders one camera image (CV_8UC3, BGR, cam.width × cam.height).
/// `cam2global` is the camera → global pose at capture time; `frame` and
/// `cam_index` select the exposure variation and the noise stream.
cv::Mat render_camera(const GroundPaint& paint, const ScenePlan& scene, const RigCamera& cam,
                      const Pose3& cam2global, const std::vector<Box>& boxes, int frame,
                      int cam_index);

/// One LIDAR_TOP sweep: 32 rings (-30.67° .. +10.67°) × `azimuth_steps`
/// rays; returns the returns within 1–70 m as 5 floats per point (x, y, z
/// in the lidar frame, intensity 0–255, ring 0–31), the nuScenes .pcd.bin
/// layout.
std::vector<float> sample_lidar(const GroundPaint& paint, const Pose3& lidar2global,
                                const std::vector<Box>& boxes, int azimuth_steps, uint64_t seed);

/// Result of casting one ray.
struct RayHit {
  enum Kind { kSky, kGround, kBox } kind = kSky;
  double t = 0;  ///< ray parameter (distance if dir is unit)
  int box = -1;  ///< index into boxes
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

/// Nearest hit of origin + t·dir (t > 0) with the ground plane and the boxes.
RayHit cast_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                const std::vector<Box>& boxes);

}  // namespace dtcl::synth
