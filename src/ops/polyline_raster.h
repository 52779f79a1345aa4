// Differentiable soft rasterisation of polylines (the MCL map-occupancy
// rasteriser, spec decision 5 / model.md §8).
//
// Each polyline n (P points, P − 1 segments) becomes a soft occupancy image
//
//   occ[n, i, j] = w_n · exp(−d² / (2σ²))   if d ≤ R = cutoff·σ,
//                  0                         otherwise,
//
// where d is the distance from the centre of pixel (row i, col j), i.e. the
// point (x, y) = (j + 0.5, i + 0.5), to the nearest segment of the polyline.
// Points are in pixel units of the H×W canvas: x = column, y = row (a point
// at (0, 0) is the top-left corner of pixel (0, 0)). The result is
// differentiable w.r.t. the points (through the nearest point of the nearest
// segment) and the weights. The truncation at R makes the fast kernel local
// (it visits only pixels within R of a segment's bounding box); it leaves a
// step of w·exp(−cutoff²/2) at d = R (0.011·w for the default cutoff 3).
// A closed polygon is a polyline whose last point repeats the first.
//
//   // 50 predicted instances x 20 points on the 400 x 200 MCL canvas (0.15 m)
//   dtcl::ops::PolylineRasterOptions opt;   // 400 x 200, sigma 1 px
//   at::Tensor occ = dtcl::ops::polyline_raster(pts,    // [50, 20, 2] pixels
//                                               probs,  // [50], 0 = ignored
//                                               opt);   // -> [50, 400, 200]
//   // per-class map: e.g. occ.index_select(0, class_ids).amax(0)
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

struct PolylineRasterOptions {
  int64_t height = 400;  ///< H, canvas rows
  int64_t width = 200;   ///< W, canvas columns
  double sigma = 1.0;    ///< Gaussian width σ in pixels, > 0
  double cutoff = 3.0;   ///< support radius R in units of σ, > 0
};

/// polylines [N, P, 2] floating, (x = column, y = row) in pixels, P ≥ 2;
/// weights [N] (same dtype and device), typically a class probability or a
/// 0/1 mask. Returns [N, H, W].
at::Tensor polyline_raster(const at::Tensor& polylines, const at::Tensor& weights,
                           const PolylineRasterOptions& options = {},
                           KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
