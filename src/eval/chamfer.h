// Symmetric Chamfer distance between two resampled polylines, with the exact
// arithmetic of MapTR's `custom_polyline_score` (scipy cdist + numpy mean):
//
//   CD = (mean_i min_j |p_i - g_j| + mean_j min_i |p_i - g_j|) / 2
//
// Distances are Euclidean point to point (not point to segment). The value is
// blind to the direction of either line.
//
//   dtcl::eval::PointSet p(pred_100), g(gt_100);
//   double cd = dtcl::eval::chamfer_distance(p, g);
#pragma once

#include <vector>

#include "core/geometry/polyline.h"

namespace dtcl::eval {

/// A polyline's points stored as separate x / y arrays padded to a multiple
/// of 4 with far-away points, plus its bounding box; the layout the Chamfer
/// kernel vectorises over. Coordinates in metres.
struct PointSet {
  PointSet() = default;
  explicit PointSet(const Polyline& line);

  int size() const { return n; }

  int n = 0;              ///< real points
  std::vector<double> x;  ///< padded to a multiple of 4
  std::vector<double> y;
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;  ///< bounding box of the real points
};

/// The Chamfer distance (metres) of two non-empty point sets.
double chamfer_distance(const PointSet& a, const PointSet& b);

/// chamfer_distance(a, b) when it is <= `limit`; otherwise either that
/// value or +infinity (the computation stops once the part already summed
/// exceeds the limit). The value returned is bit-identical to
/// chamfer_distance.
double chamfer_distance_within(const PointSet& a, const PointSet& b, double limit);

/// A lower bound of chamfer_distance(a, b), from each point's distance to the
/// other set's bounding box (O(n) instead of O(n^2)); never larger than the
/// exact value.
double chamfer_lower_bound(const PointSet& a, const PointSet& b);

/// Distance between the two bounding boxes (0 when they overlap); a lower
/// bound of chamfer_lower_bound.
double bbox_distance(const PointSet& a, const PointSet& b);

}  // namespace dtcl::eval
