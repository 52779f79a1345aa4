// 2-D polylines and map instances in metres, and arc-length resampling with
// the exact arithmetic of shapely/GEOS `LineString.interpolate`, so ground
// truth and evaluation agree with MapTR's numbers to the last digit.
#pragma once

#include <string>
#include <vector>

namespace dtcl {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
  bool operator==(const Point2& o) const { return x == o.x && y == o.y; }
  bool operator!=(const Point2& o) const { return !(*this == o); }
};

using Polyline = std::vector<Point2>;

/// One vectorised map element: a class label (index into the configured class
/// names) and its vertices in the model frame (metres).
struct MapInstance {
  int label = 0;
  Polyline points;
};

/// A predicted map element with its confidence.
struct ScoredInstance {
  int label = 0;
  double score = 0.0;
  Polyline points;
};

/// Sum of segment lengths (GEOS summation order).
double polyline_length(const Polyline& line);

/// True when the polyline has >= 3 vertices and its first vertex equals the
/// last (a closed ring, e.g. a pedestrian crossing).
bool is_closed(const Polyline& line);

/// The point at arc-length `distance` along `line`, as GEOS'
/// LengthIndexedLine::extractPoint (distance clamped to [0, length]).
Point2 interpolate(const Polyline& line, double distance);

/// `n` points at distances linspace(0, length, n) along `line` (numpy
/// linspace arithmetic: d_k = k * (length / (n - 1)), d_{n-1} = length).
/// A line with one vertex or zero length gives n copies of its first vertex.
Polyline resample_by_arc_length(const Polyline& line, int n);

}  // namespace dtcl
