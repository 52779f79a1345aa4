// Raster ground truth for VPPSM supervision (model.md §2.4,
// `RasterizeMapVectors`): per-instance binary masks and a semantic mask on
// the BEV grid. Plain C++ (OpenCV drawing); data/pipeline turns them into
// tensors.
//
//   RasterSpec spec;                       // 200 × 100 over x ±15, y ±30
//   RasterTargets r = rasterize_instances(gt, spec);
//   // r.instance_masks.size() == M + 1 (channel 0 empty), each H*W bytes
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry/polyline.h"
#include "data/map/instance_targets.h"

namespace dtcl::data::map {

struct RasterSpec {
  int height = 200;     ///< rows, along y (row 0 ↔ y = ymin)
  int width = 100;      ///< columns, along x (col 0 ↔ x = xmin)
  int thickness = 3;    ///< polyline thickness in pixels (cv2.polylines)
  int num_points = 20;  ///< dividers / boundaries are resampled to this many
  Range2d range;        ///< model-frame range the canvas covers
  /// Label of the pedestrian-crossing class (its instances contribute their
  /// two longest edges as open lines, HDMapNet style); -1 = none.
  int ped_crossing_label = 1;
};

struct RasterTargets {
  int height = 0;
  int width = 0;
  /// Row-major H*W, 0 = background, label + 1; later vectors overwrite
  /// earlier ones (order of the input: dividers, crossings, boundaries).
  std::vector<int64_t> semantic_mask;
  /// M + 1 masks of H*W bytes (0/1): channel 0 all zero, channel k the
  /// raster of raster-vector k (crossings count twice: two edges).
  std::vector<std::vector<uint8_t>> instance_masks;
  /// Label of each raster-vector (size M).
  std::vector<int> labels;
};

/// The raster vectors MapTR draws for one instance: ped crossings → their
/// two longest edges (two open 2-point lines, longest first); others → the
/// instance resampled to spec.num_points points (clamped).
std::vector<Polyline> raster_vectors(const MapInstance& inst, const RasterSpec& spec);

/// Pixel of a model-frame point: col = int((x - xmin) · W / (xmax - xmin)),
/// row = int((y - ymin) · H / (ymax - ymin)) — truncation toward zero as
/// numpy's astype(int32).
std::array<int, 2> to_pixel(const Point2& p, const RasterSpec& spec);

/// Draws every instance (in order) into instance masks and the semantic mask.
RasterTargets rasterize_instances(const std::vector<MapInstance>& gt, const RasterSpec& spec);

}  // namespace dtcl::data::map
