// Ego trajectories and the other vehicles (occluders) of a synthetic scene.
//
// The ego drives one lane of a grid line through an intersection at
// 5–12 m/s (smoothly varying), so consecutive 2 Hz key frames overlap by
// most of the 60 m patch. Other vehicles: a lead car in the ego lane,
// oncoming traffic, a car in a neighbouring lane and cars waiting at the
// intersection on the crossing road — boxes that hide markings from some
// cameras in some frames.
//
//   ScenePlan sc = plan_scene(world, seed, /*index=*/0, /*num_frames=*/10);
//   Pose3 ego2global = sc.ego.pose(world, 0.5);   // 0.5 s after the first key frame
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/pose.h"
#include "synth/road_network.h"

namespace dtcl::synth {

/// A mover following one lane of a grid line at lateral offset `d`,
/// travelling in direction `dir` (+1 = +u) with arc length
/// s(t) = s0 + v0·t + (va/w)·(1 − cos w·t).
struct Track {
  int line = 0;
  double dir = 1.0;
  double d = 0.0;
  double u_start = 0.0;  ///< axis coordinate where s = 0
  double s0 = 0.0, v0 = 0.0, va = 0.0, w = 0.5;
  std::vector<double> s_table;  ///< arc length at u_start + dir·k·kStep

  static constexpr double kStep = 0.05;
  /// Fills s_table far enough for `s_max` metres.
  void build(const World& world, double s_max);
  double arc(double t) const;
  /// Axis coordinate at arc length s (linear in the table; clamped).
  double u_at(double s) const;
  /// 2-D position and heading (rad) at time t (s).
  void state(const World& world, double t, Vec2* p, double* yaw) const;
  /// ego2global-style pose on the ground plane (z = 0) at time t.
  Pose3 pose(const World& world, double t) const;
};

struct Vehicle {
  Track track;
  double length = 4.5, width = 1.9, height = 1.6;  ///< metres
  double r = 0.5, g = 0.5, b = 0.5;                ///< body colour in [0, 1]
  bool truck = false;
  bool moving = true;
};

struct ScenePlan {
  int index = 0;
  std::string name;  ///< scene-0001 style
  int num_frames = 0;
  int64_t t0_us = 0;  ///< first key frame timestamp (µs)
  Track ego;
  std::vector<Vehicle> vehicles;
  double exposure = 1.0;       ///< scene brightness factor
  double sun_azimuth = 0.0;    ///< radians
  double sun_elevation = 0.8;  ///< radians
  double sky_tint = 0.0;       ///< -1 (grey) .. 1 (deep blue)
  uint64_t seed = 0;           ///< per-scene seed for textures and noise
};

/// Key frames are 0.5 s apart (2 Hz).
constexpr double kKeyFramePeriod = 0.5;

/// Plans scene `index` of a dataset with `seed`. Deterministic.
ScenePlan plan_scene(const World& world, uint64_t seed, int index, int num_frames);

}  // namespace dtcl::synth
