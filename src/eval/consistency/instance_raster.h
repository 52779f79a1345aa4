// Instance masks on MapTracker's matching canvas, and their IoU: the
// raster side of C-mAP's track building (eval/consistency/cmap.h).
//
// MapTracker (woodfrog/maptracker, tools/tracking/cmap_utils/utils.py
// draw_polylines / draw_polygons, configs' "rasterize params (for temporal
// matching use)") draws each instance alone on a canvas of `canvas_size`
// pixels covering the range: a line with cv2.polylines (open, thickness 3,
// 8-connected) at its vertices truncated to int32, a pedestrian crossing
// as a filled polygon (PIL ImageDraw.polygon, fill and outline 1), and a
// mask of fewer than 20 pixels is dilated once with a 7 × 7 elliptic kernel.
// The canvas is flipped upside down after drawing; IoU does not see that.
//
// A mask here stores only the crop of the canvas around the instance, so a
// nuScenes-val-sized input does not clear millions of full canvases.
//
//   RasterGrid g;                                   // MapTracker nuScenes
//   InstanceMask m = draw_line_mask(canvas_pts, g); // canvas pixel coords
//   double iou = mask_iou(m, other);
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry/polyline.h"

namespace dtcl::eval {

/// The canvas. Defaults: MapTracker's nuScenes configs (roi_size (60, 30),
/// pc_range[:2] (-30, -15), canvas_size (200, 100), thickness 3).
struct RasterGrid {
  double origin_x = -30.0, origin_y = -15.0;  ///< range minimum (metres)
  double size_x = 60.0, size_y = 30.0;        ///< range extent (metres)
  int width = 200, height = 100;              ///< canvas pixels along x / y
  int thickness = 3;                          ///< polyline thickness (pixels)
};

/// Pixels below which a mask is dilated (MapTracker: `result.sum() < 20`).
constexpr int64_t kSmallMaskPixels = 20;
/// The dilation kernel's size (MapTracker: MORPH_ELLIPSE, (7, 7)).
constexpr int kSmallMaskKernel = 7;

/// A binary mask: the canvas pixels set, stored as the crop
/// [x0, x0 + w) × [y0, y0 + h) of the canvas (row-major bytes 0 / 1).
struct InstanceMask {
  int x0 = 0, y0 = 0, w = 0, h = 0;
  std::vector<uint8_t> px;
  int64_t area = 0;  ///< pixels set
};

/// The mask of an open polyline. `pts` are canvas coordinates
/// ((x - origin) / size * canvas pixels, before truncation).
InstanceMask draw_line_mask(const Polyline& pts, const RasterGrid& g);

/// The mask of a filled polygon (the ring is closed if its ends differ).
InstanceMask draw_polygon_mask(const Polyline& pts, const RasterGrid& g);

/// Intersection over union (0 when they do not intersect), as MapTracker's
/// _mask_iou.
double mask_iou(const InstanceMask& a, const InstanceMask& b);

}  // namespace dtcl::eval
