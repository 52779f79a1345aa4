// MapTRv2's auxiliary segmentation ground truth (datasets/
// nuscenes_offlinemap_dataset.py and av2_offlinemap_dataset.py,
// VectorizedLocalMap.gen_vectorized_samples with aux_seg on), drawn from
// the same raw GT polylines the vector targets come from. Plain C++
// (OpenCV drawing, exactly cv2.polylines); data/loader turns them into
// tensors.
//
//   BEV: every instance's raw vertices → canvas pixels (x · W / range_w +
//   W / 2, y · H / range_h + H / 2, truncated to int as numpy's int32 cast),
//   cv2.polylines open, thickness 3 (VectorizedLocalMap's default).
//   PV: every instance resampled to 200 points at linspace(0, length, 200),
//   lifted to z = -1.6 m (MapTRv2's nuScenes LiDAR-frame constant),
//   projected by diag(1/32, 1/32, 1, 1) · model2img, points with depth <= 0
//   dropped, the rest divided by (depth + 1e-7), truncated, cv2.polylines
//   open, thickness pv_thickness (1) on the (H/32) × (W/32) feature grid.
//
// Masks have one channel per class (channel = label); MapTRv2's
// class-agnostic mask (seg_classes = 1) is their union, which the loss
// takes (losses/seg_loss.h).
//
//   BevSegSpec spec{200, 100, 3, range, 3};
//   std::vector<uint8_t> m = bev_seg_mask(sample.gt, spec);   // 3 × 200 × 100
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry/polyline.h"
#include "core/geometry/range2d.h"

namespace dtcl::data::map {

struct BevSegSpec {
  int height = 200;     ///< rows (↔ y, row 0 = ymin), data.bev_h
  int width = 100;      ///< columns (↔ x, col 0 = xmin), data.bev_w
  int thickness = 3;    ///< cv2.polylines thickness (MapTRv2 VectorizedLocalMap default 3)
  Range2d range;        ///< the canvas covers data.pc_range
  int num_classes = 3;  ///< channels (labels index them)
};

struct PvSegSpec {
  int feat_h = 15;        ///< feature rows = padded image height / down_sample
  int feat_w = 25;        ///< feature columns = padded image width / down_sample
  int down_sample = 32;   ///< pixels per feature cell (MapTRv2 feat_down_sample)
  int thickness = 1;      ///< cv2.polylines thickness (MapTRv2 pv_thickness)
  double z = -1.6;        ///< model-frame height of the lines (MapTRv2 line_ego_to_pvmask)
  int num_samples = 200;  ///< points per line (MapTRv2 line_ego_to_pvmask)
  int num_classes = 3;    ///< channels (labels index them)
};

/// The pixel MapTRv2's line_ego_to_mask gives a model-frame point: (col,
/// row) = (int(sx · (x − cx) + W/2), int(sy · (y − cy) + H/2)) with
/// sx = W / range width, sy = H / range height and (cx, cy) the range
/// centre (0 for MapTR's ego-centred patches, where this is its formula).
std::array<int, 2> bev_seg_pixel(const Point2& p, const BevSegSpec& spec);

/// numpy's float64 → int32 cast on x86: truncation toward zero; NaN, ±inf
/// and values outside the int32 range become INT32_MIN.
int numpy_int32(double v);

/// uint8 [num_classes, height, width] row-major, 1 on every instance's line.
/// Instances with < 2 vertices or a label outside [0, num_classes) are skipped.
std::vector<uint8_t> bev_seg_mask(const std::vector<MapInstance>& gt, const BevSegSpec& spec);

/// One camera's mask, uint8 [num_classes, feat_h, feat_w] row-major.
/// model2img: model frame → pixels of the padded, scaled network input
/// (the loader's img_aug · model2img, MapTRv2's img_metas lidar2img).
std::vector<uint8_t> pv_seg_mask(const std::vector<MapInstance>& gt,
                                 const Eigen::Matrix4d& model2img, const PvSegSpec& spec);

}  // namespace dtcl::data::map
