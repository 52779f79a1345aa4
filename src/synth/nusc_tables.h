// The 13 nuScenes tables (data.md §1.2) of a synthetic dataset, collected
// row by row while scenes are generated and written as `<root>/<version>/
// <table>.json` (one JSON array per table, tokens 32 hex digits).
//
//   NuscTables t(seed, rig);
//   t.add_scene(plan, rig, ego_poses, ...);   // see synth_dataset.cpp
//   t.write(root + "/v1.0-mini");
//
// ego_pose tokens equal their sample_data tokens (as in nuScenes).
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/geometry/pose.h"
#include "synth/camera_rig.h"
#include "synth/scene_plan.h"

namespace dtcl::synth {

/// The channels a synthetic sample has: the 6 cameras then LIDAR_TOP.
constexpr int kNumChannels = 7;

/// One captured blob of a key frame.
struct Capture {
  std::string filename;   ///< relative to the dataset root
  int64_t timestamp = 0;  ///< µs
  Pose3 ego2global;       ///< at the blob's own timestamp
  int width = 0, height = 0;
};

/// A vehicle annotation at a key frame (global frame).
struct Annotation {
  int vehicle = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double yaw = 0;
  double width = 0, length = 0, height = 0;
  bool truck = false, moving = true;
};

class NuscTables {
 public:
  NuscTables(uint64_t seed, const Rig& rig);

  /// Adds one scene driven in `location` (its log's location):
  /// captures[frame][channel] (channels in kNumChannels order),
  /// annotations[frame].
  void add_scene(const ScenePlan& scene,
                 const std::vector<std::array<Capture, kNumChannels>>& captures,
                 const std::vector<std::vector<Annotation>>& annotations,
                 const std::string& location);
  /// A map table row: the semantic-prior raster `filename` of `location`,
  /// listing the logs of that location's scenes.
  void add_map(const std::string& filename, const std::string& location);

  /// Writes the 13 tables into `dir` (created if needed).
  void write(const std::string& dir) const;

  static const char* channel(int c);

 private:
  std::string token(uint64_t kind, uint64_t a = 0, uint64_t b = 0, uint64_t c = 0) const;
  /// Token of key frame f of scene si, "" outside [0, n).
  std::string sample_token(uint64_t si, int f, int n) const;
  // The parts of add_scene: one calibrated sensor per channel; samples with
  // their sample data and ego poses; instances with their annotation chains.
  void add_calibrations(uint64_t si);
  void add_samples(uint64_t si, const std::string& scene_token,
                   const std::vector<std::array<Capture, kNumChannels>>& captures);
  void add_annotations(uint64_t si, const std::vector<std::vector<Annotation>>& annotations);

  uint64_t seed_;
  Rig rig_;
  /// The map rows: raster filename and location.
  std::vector<std::pair<std::string, std::string>> maps_;
  nlohmann::json scene_, sample_, sample_data_, ego_pose_, calibrated_sensor_, sensor_, log_,
      instance_, sample_annotation_, category_, attribute_, visibility_;
  /// The log token and location of every scene, in scene order.
  std::vector<std::pair<std::string, std::string>> log_locations_;
};

}  // namespace dtcl::synth
