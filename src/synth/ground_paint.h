// A material raster of the world's ground around one scene: grass,
// sidewalk, kerb, asphalt, white and yellow paint, rasterised from the
// World's polygons and painted lines at 5 cm per cell (sub-pixel exact
// polygon edges), plus the procedural textures that shade each material.
//
//   GroundPaint paint(world, x0, y0, x1, y1);        // global metres
//   Material m = paint.material(x, y);
//   Eigen::Vector3f rgb = paint.albedo(x, y, seed);    // linear [0, 1]
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include <vector>

#include "core/geometry/pose.h"
#include "synth/road_network.h"

namespace dtcl::synth {

enum class Material : uint8_t { kGrass = 0, kSidewalk, kKerb, kAsphalt, kWhitePaint, kYellowPaint };

class GroundPaint {
 public:
  /// Rasterises [x0, x1] × [y0, y1] (global metres) at `res` metres/cell.
  GroundPaint(const World& world, double x0, double y0, double x1, double y1, double res = 0.05);

  /// The material at a global point (grass outside the raster).
  Material material(double x, double y) const;
  /// Textured albedo (RGB, linear [0, 1]) at a global point, bilinear over
  /// the 4 nearest cells so that marking edges are anti-aliased.
  Eigen::Vector3f albedo(double x, double y, uint64_t seed) const;

  const cv::Mat& raster() const { return mat_; }
  double res() const { return res_; }

 private:
  cv::Mat mat_;  // CV_8UC1 of Material
  double x0_, y0_, res_;
};

/// The paint of the bounding box of `poses` (their translations) grown by
/// `margin` metres on every side: what every camera and sweep taken from
/// those poses can see.
GroundPaint paint_around(const World& world, const std::vector<Pose3>& poses, double margin = 75.0);

/// Base colour of a material (RGB, linear [0, 1]).
Eigen::Vector3f material_colour(Material m);

/// Smooth value noise in [0, 1] at (x, y) with lattice spacing `scale` metres.
float value_noise(double x, double y, double scale, uint64_t seed);

/// The centre points of painted marks along every painted line, `spacing`
/// metres apart (dash centres for dashed lines) — points that must render
/// as paint. Used by the tests of geometric truth.
std::vector<Vec2> paint_sample_points(const World& world, double spacing);

}  // namespace dtcl::synth
