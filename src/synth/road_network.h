// The procedural road network of the synthetic world (global map frame,
// metres, z = 0 ground plane).
//
// A jittered grid of straight grid lines (roads along x or y). Between two
// intersections a road piece is straight or bends sideways by a smooth bump
// (zero offset and slope at both ends, so pieces meet the square
// intersection boxes exactly). Each grid line has 1–3 lanes per direction,
// a centre divider (double solid yellow) or a painted median (two solid
// yellow lines around a hatched strip), dashed white lane dividers,
// curbs, 3 m sidewalks and grass beyond. Intersection arms carry zebra
// crossings and stop lines. Outer lines run past the last intersection and
// end in a dead end.
//
//   World w = build_world(seed, /*num_nodes=*/4);
//   Eigen::Vector2d p = w.lines[0].point(u, d);   // axis position u, lateral d
//
// Everything the map writer stores and everything the renderer paints comes
// from the same World, so ground truth and pixels agree by construction.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace dtcl::synth {

using Vec2 = Eigen::Vector2d;
using Ring = std::vector<Vec2>;  ///< polygon exterior, not closed (first != last)

/// One road between two intersections (or an intersection and a dead end).
struct RoadPiece {
  double u0 = 0, u1 = 0;  ///< axis coordinates of its ends
  double amp = 0;         ///< lateral bump amplitude (m); 0 = straight
  bool box0 = true;       ///< u0 end touches an intersection box
  bool box1 = true;       ///< u1 end touches an intersection box
  /// Lateral offset of the centreline at u and its derivative d/du.
  double offset(double u) const;
  double slope(double u) const;
};

struct GridLine {
  bool vertical = false;  ///< true: road along +y at x = pos; false: along +x at y = pos
  double pos = 0;
  int lanes = 1;  ///< lanes per direction
  double lane_width = 3.5;
  double median = 0;  ///< painted median width (0 = double yellow centre line)
  double umin = 0, umax = 0;
  std::vector<RoadPiece> pieces;  ///< ordered by u

  double half_width() const { return 0.5 * median + lanes * lane_width; }
  /// Unit axis direction and left normal.
  Vec2 axis() const { return vertical ? Vec2(0, 1) : Vec2(1, 0); }
  Vec2 normal() const { return vertical ? Vec2(-1, 0) : Vec2(0, 1); }
  /// Centreline offset (0 inside intersections).
  double offset(double u) const;
  double slope(double u) const;
  /// The point at axis coordinate u and lateral offset d (left of +u
  /// positive), measured along the local normal of the centreline.
  Vec2 point(double u, double d) const;
  /// Unit tangent (direction of +u) at u.
  Vec2 tangent(double u) const;
};

enum class PaintKind { kWhiteSolid, kWhiteDashed, kYellowSolid };

/// A painted line: its centre polyline and width; dashed lines are painted
/// in dash_on/dash_off pieces along their arc length starting at an `on`.
struct PaintLine {
  std::vector<Vec2> line;
  double width = 0.15;
  PaintKind kind = PaintKind::kWhiteSolid;
  double dash_on = 3.0, dash_off = 5.0;
};

struct MapLine {
  std::vector<Vec2> line;
  bool road_divider = false;  ///< true: road_divider layer; false: lane_divider
  int road_segment = -1;      ///< index into World::road_segments
  int grid_line = -1;         ///< owner line
  double ua = 0, ub = 0;      ///< axis extent on its line
  double d = 0;               ///< lateral offset on its line
};

struct MapPolygon {
  Ring ring;
  int grid_line = -1;  ///< owner line (-1 for intersections)
  bool is_intersection = false;
};

struct Crossing {
  Ring ring;  ///< 4 corners
  int grid_line = -1;
  double ua = 0, ub = 0;  ///< axis extent on its line
  int road_segment = -1;  ///< index into World::road_segments
};

struct World {
  std::string location;
  std::vector<double> xs, ys;             ///< grid node coordinates
  std::vector<GridLine> lines;            ///< rows (horizontal) first, then columns
  std::vector<MapPolygon> road_segments;  ///< road pieces and intersection boxes
  std::vector<MapPolygon> lanes;
  std::vector<MapLine> dividers;    ///< road and lane dividers (GT class 0)
  std::vector<Crossing> crossings;  ///< GT class 1
  std::vector<MapPolygon> walkways;
  std::vector<MapPolygon> stop_lines;
  std::vector<PaintLine> paint;          ///< every painted line marking
  std::vector<Ring> paint_areas;         ///< zebra stripes, stop lines, median hatching (white)
  std::vector<std::vector<Vec2>> curbs;  ///< road boundaries (open polylines), GT class 2
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;  ///< extent incl. sidewalks

  /// Index of the horizontal line j / vertical line i.
  int row(int j) const { return j; }
  int col(int i) const { return static_cast<int>(ys.size()) + i; }
};

/// Builds a world of num_nodes × num_nodes intersections for `seed`.
/// Deterministic. num_nodes must be in [2, 12].
World build_world(uint64_t seed, int num_nodes);

/// Polyline sampled along a grid line from ua to ub at lateral offset d,
/// with vertices at most `step` metres apart (ends included).
std::vector<Vec2> sample_line(const GridLine& g, double ua, double ub, double d, double step = 2.0);

/// Rounds to the map file's 1 mm grid (what the map writer stores).
Vec2 round_mm(const Vec2& p);

}  // namespace dtcl::synth
