// The options of the synthetic world generator and what it reports, with
// the small rules that both of its outputs (nuScenes tables, Argoverse 2
// logs) follow: the config head, the render threads, the validation scenes
// and the world size.
//
//   SynthOptions o;  o.out = "/tmp/s";  o.scenes = 4;
//   std::vector<int> val = val_scene_indices(o.scenes);   // {3}
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synth/camera_rig.h"

namespace dtcl::synth {

/// What `dtcl synth` writes: a nuScenes dataset or Argoverse 2 sensor logs.
enum class OutputFormat { kNuscenes, kAv2 };

/// Parses "nuscenes" | "av2"; throws dtcl::Error(kUsage, "--format").
OutputFormat parse_format(const std::string& name);

struct SynthOptions {
  std::string out;  ///< dataset root (created)
  int scenes = 8;   ///< number of scenes (>= 1)
  int frames = 10;  ///< key frames per scene (>= 2); AV2: lidar sweeps per log (10 Hz)
  uint64_t seed = 0;
  SizePreset size = SizePreset::kTiny;
  int threads = 0;  ///< render threads; 0 = all cores
  /// Absolute path written as `_base_` into config.yaml ("" = no config.yaml).
  std::string base_config;
  bool preview = false;  ///< also write <out>/preview.png (contact sheet; nuScenes only)
  /// Towns (separate road networks and map locations, synth/towns.h); >= 2
  /// also writes the geographic split (whole towns in val) into
  /// splits.json. nuScenes only; 1 = the single-town world.
  int towns = 1;
  OutputFormat format = OutputFormat::kNuscenes;
};

struct SynthStats {
  int scenes = 0, frames = 0, images = 0, sweeps = 0;
  int train_scenes = 0, val_scenes = 0;
  int towns = 1;
  /// The geographic split's sizes (towns >= 2; 0 otherwise).
  int geographic_train_scenes = 0, geographic_val_scenes = 0;
  double seconds = 0;            ///< whole generation
  double render_seconds = 0;     ///< images + sweeps (rendering and encoding)
  double images_per_second = 0;  ///< camera images / render_seconds
  int threads = 0;
  std::string preview_path;  ///< set when options.preview
};

/// The first lines of DIR/config.yaml: a comment naming the generator
/// options, `_base_: <options.base_config>`, `data:` and `  root: <root>`.
std::string config_yaml_head(const SynthOptions& options, const std::string& root);

/// Render threads for `options.threads` (0 = all cores).
int render_threads(const SynthOptions& options);

/// Scene names of the validation split for `scenes` scenes: every fifth
/// scene (scene-0005, scene-0010, ...); with fewer than 5 scenes the last
/// one; with one scene it is in both splits.
std::vector<int> val_scene_indices(int scenes);

/// Intersections per side of the world grid for a scene count.
int world_nodes_for(int scenes);

}  // namespace dtcl::synth
