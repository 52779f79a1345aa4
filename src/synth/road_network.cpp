#include "synth/road_network.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "synth/synth_random.h"

namespace dtcl::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeadEnd = 60.0;  // road length past the outer intersections
constexpr double kSidewalk = 3.0;

Ring quad(const GridLine& g, double ua, double ub, double da, double db) {
  // Counter-clockwise for da < db when ua < ub (left normal is +d).
  std::vector<Vec2> lo = sample_line(g, ua, ub, da);
  std::vector<Vec2> hi = sample_line(g, ua, ub, db);
  Ring r;
  r.insert(r.end(), lo.begin(), lo.end());
  r.insert(r.end(), hi.rbegin(), hi.rend());
  return r;
}

}  // namespace

Vec2 round_mm(const Vec2& p) {
  return Vec2(std::round(p.x() * 1000.0) / 1000.0, std::round(p.y() * 1000.0) / 1000.0);
}

double RoadPiece::offset(double u) const {
  if (amp == 0.0) return 0.0;
  const double t = (u - u0) / (u1 - u0);
  return 0.5 * amp * (1.0 - std::cos(2.0 * kPi * t));
}

double RoadPiece::slope(double u) const {
  if (amp == 0.0) return 0.0;
  const double L = u1 - u0;
  return amp * kPi / L * std::sin(2.0 * kPi * (u - u0) / L);
}

double GridLine::offset(double u) const {
  for (const auto& p : pieces) {
    if (u >= p.u0 && u <= p.u1) return p.offset(u);
  }
  return 0.0;
}

double GridLine::slope(double u) const {
  for (const auto& p : pieces) {
    if (u >= p.u0 && u <= p.u1) return p.slope(u);
  }
  return 0.0;
}

Vec2 GridLine::tangent(double u) const { return (axis() + normal() * slope(u)).normalized(); }

Vec2 GridLine::point(double u, double d) const {
  const Vec2 base = vertical ? Vec2(pos, 0) : Vec2(0, pos);
  const Vec2 c = base + axis() * u + normal() * offset(u);
  const Vec2 t = tangent(u);
  return c + Vec2(-t.y(), t.x()) * d;
}

std::vector<Vec2> sample_line(const GridLine& g, double ua, double ub, double d, double step) {
  bool curved = false;
  const double lo = std::min(ua, ub), hi = std::max(ua, ub);
  for (const auto& p : g.pieces) {
    if (p.amp != 0.0 && p.u1 > lo && p.u0 < hi) curved = true;
  }
  const int n = curved ? std::max(1, static_cast<int>(std::ceil((hi - lo) / step))) : 1;
  std::vector<Vec2> out;
  out.reserve(n + 1);
  for (int k = 0; k <= n; ++k) {
    const double u = (k == n) ? ub : ua + (ub - ua) * static_cast<double>(k) / n;
    out.push_back(round_mm(g.point(u, d)));
  }
  return out;
}

namespace {

// Intersection coordinates: 90–130 m apart, rounded to 0.1 m.
void place_nodes(World& w, SynthRng& rng, int n) {
  double x = 100.0, y = 100.0;
  for (int i = 0; i < n; ++i) {
    w.xs.push_back(std::round(x * 10.0) / 10.0);
    w.ys.push_back(std::round(y * 10.0) / 10.0);
    x += rng.uniform(90.0, 130.0);
    y += rng.uniform(90.0, 130.0);
  }
}

// One horizontal road per row, then one vertical road per column.
void add_grid_lines(World& w, SynthRng& rng, int n) {
  auto make_line = [&](bool vertical, double pos) {
    GridLine g;
    g.vertical = vertical;
    g.pos = pos;
    g.lanes = rng.integer(1, 3);
    g.lane_width = std::round(rng.uniform(3.2, 3.7) * 100.0) / 100.0;
    g.median = rng.chance(0.3) ? std::round(rng.uniform(1.5, 3.0) * 100.0) / 100.0 : 0.0;
    return g;
  };
  for (int j = 0; j < n; ++j) w.lines.push_back(make_line(false, w.ys[j]));
  for (int i = 0; i < n; ++i) w.lines.push_back(make_line(true, w.xs[i]));
}

// Pieces: between the boxes of the crossing lines, some of them curved.
void cut_pieces(World& w, SynthRng& rng, int n) {
  for (int li = 0; li < 2 * n; ++li) {
    GridLine& g = w.lines[li];
    const bool vertical = g.vertical;
    const std::vector<double>& nodes = vertical ? w.ys : w.xs;
    auto cross_half = [&](int k) { return w.lines[vertical ? w.row(k) : w.col(k)].half_width(); };
    g.umin = nodes.front() - cross_half(0) - kDeadEnd;
    g.umax = nodes.back() + cross_half(n - 1) + kDeadEnd;
    for (int k = 0; k <= n; ++k) {
      RoadPiece p;
      p.box0 = k > 0;
      p.box1 = k < n;
      p.u0 = p.box0 ? nodes[k - 1] + cross_half(k - 1) : g.umin;
      p.u1 = p.box1 ? nodes[k] - cross_half(k) : g.umax;
      if (p.box0 && p.box1 && rng.chance(0.45)) {
        const double L = p.u1 - p.u0;
        const double a = std::min(rng.uniform(4.0, 9.0), 0.3 * L / kPi);
        p.amp = rng.chance(0.5) ? a : -a;
      }
      g.pieces.push_back(p);
    }
  }
}

void add_intersection_boxes(World& w, int n) {
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double hx = w.lines[w.col(i)].half_width(), hy = w.lines[w.row(j)].half_width();
      MapPolygon box;
      box.is_intersection = true;
      box.ring = {round_mm({w.xs[i] - hx, w.ys[j] - hy}), round_mm({w.xs[i] + hx, w.ys[j] - hy}),
                  round_mm({w.xs[i] + hx, w.ys[j] + hy}), round_mm({w.xs[i] - hx, w.ys[j] + hy})};
      w.road_segments.push_back(box);
    }
  }
}

// The road segment of piece `p` of line `li` with its lanes, walkways and
// curbs (dead ends closed across). Returns the segment's index.
int add_piece_surfaces(World& w, int li, const RoadPiece& p) {
  const GridLine& g = w.lines[li];
  const double H = g.half_width(), m = 0.5 * g.median, lw = g.lane_width;
  MapPolygon seg;
  seg.grid_line = li;
  seg.ring = quad(g, p.u0, p.u1, -H, H);
  const int seg_index = static_cast<int>(w.road_segments.size());
  w.road_segments.push_back(seg);
  for (int k = 0; k < g.lanes; ++k) {
    for (int side : {-1, 1}) {
      const double a = m + k * lw, b = m + (k + 1) * lw;
      MapPolygon lane;
      lane.grid_line = li;
      lane.ring = side > 0 ? quad(g, p.u0, p.u1, a, b) : quad(g, p.u0, p.u1, -b, -a);
      w.lanes.push_back(lane);
    }
  }
  for (int side : {-1, 1}) {
    MapPolygon walk;
    walk.grid_line = li;
    walk.ring =
        side > 0 ? quad(g, p.u0, p.u1, H, H + kSidewalk) : quad(g, p.u0, p.u1, -H - kSidewalk, -H);
    w.walkways.push_back(walk);
    w.curbs.push_back(sample_line(g, p.u0, p.u1, side * H));
  }
  if (!p.box0) w.curbs.push_back({round_mm(g.point(p.u0, -H)), round_mm(g.point(p.u0, H))});
  if (!p.box1) w.curbs.push_back({round_mm(g.point(p.u1, -H)), round_mm(g.point(p.u1, H))});
  return seg_index;
}

// Crossings and stop lines at the ends of piece `p` that meet an
// intersection. Narrows [ua, ub], the span left for the dividers.
void add_crossings(World& w, SynthRng& rng, int li, const RoadPiece& p, int seg_index, double& ua,
                   double& ub) {
  const GridLine& g = w.lines[li];
  const double H = g.half_width(), m = 0.5 * g.median;
  for (int end : {0, 1}) {
    const bool box = end == 0 ? p.box0 : p.box1;
    if (!box || !rng.chance(0.8)) continue;
    const double cw = std::round(rng.uniform(3.0, 4.5) * 10.0) / 10.0;
    const double dir = end == 0 ? 1.0 : -1.0;  // from the box into the piece
    const double u_box = end == 0 ? p.u0 : p.u1;
    const double c0 = u_box + dir * 0.5, c1 = u_box + dir * (0.5 + cw);
    Crossing c;
    c.grid_line = li;
    c.ua = std::min(c0, c1);
    c.ub = std::max(c0, c1);
    c.road_segment = seg_index;
    c.ring = {round_mm(g.point(c.ua, -H)), round_mm(g.point(c.ub, -H)), round_mm(g.point(c.ub, H)),
              round_mm(g.point(c.ua, H))};
    w.crossings.push_back(c);
    // Zebra stripes: 0.5 m bars along the road, 0.5 m apart.
    for (double d = -H + 0.35; d + 0.5 <= H - 0.1; d += 1.0) {
      w.paint_areas.push_back({g.point(c.ua + 0.2, d), g.point(c.ub - 0.2, d),
                               g.point(c.ub - 0.2, d + 0.5), g.point(c.ua + 0.2, d + 0.5)});
    }
    // Stop line across the lanes approaching the box.
    const double s0 = u_box + dir * (0.5 + cw + 0.8), s1 = s0 + dir * 0.4;
    const double da = end == 0 ? m : -H, db = end == 0 ? H : -m;
    MapPolygon stop;
    stop.grid_line = li;
    stop.ring = quad(g, std::min(s0, s1), std::max(s0, s1), da, db);
    w.stop_lines.push_back(stop);
    w.paint_areas.push_back(stop.ring);
    if (end == 0)
      ua = std::max(s0, s1) + 0.8;
    else
      ub = std::min(s0, s1) - 0.8;
  }
}

// The centre divider(s) (solid yellow; with a hatched median) and the dashed
// lane dividers between the lanes of one direction, over [ua, ub].
void add_dividers(World& w, int li, int seg_index, double ua, double ub) {
  const GridLine& g = w.lines[li];
  const double m = 0.5 * g.median, lw = g.lane_width;
  if (g.median == 0.0) {
    w.dividers.push_back({sample_line(g, ua, ub, 0.0), true, seg_index, li, ua, ub, 0.0});
    for (double d : {-0.1, 0.1}) {
      w.paint.push_back({sample_line(g, ua, ub, d), 0.1, PaintKind::kYellowSolid});
    }
  } else {
    for (double d : {-m, m}) {
      w.dividers.push_back({sample_line(g, ua, ub, d), true, seg_index, li, ua, ub, d});
      w.paint.push_back({sample_line(g, ua, ub, d), 0.15, PaintKind::kYellowSolid});
    }
    for (double u = ua + 1.0; u + 0.35 + g.median <= ub; u += 4.0) {
      w.paint_areas.push_back({g.point(u, -m + 0.15), g.point(u + 0.35, -m + 0.15),
                               g.point(u + 0.35 + g.median - 0.3, m - 0.15),
                               g.point(u + g.median - 0.3, m - 0.15)});
    }
  }
  for (int k = 1; k < g.lanes; ++k) {
    for (int side : {-1, 1}) {
      const double d = side * (m + k * lw);
      w.dividers.push_back({sample_line(g, ua, ub, d), false, seg_index, li, ua, ub, d});
      PaintLine pl{sample_line(g, ua, ub, d), 0.15, PaintKind::kWhiteDashed, 3.0, 5.0};
      w.paint.push_back(pl);
    }
  }
}

// The world's extent: the bounding box of the walkways.
void set_bounds(World& w) {
  w.xmin = w.ymin = 1e30;
  w.xmax = w.ymax = -1e30;
  for (const auto& poly : w.walkways) {
    for (const auto& v : poly.ring) {
      w.xmin = std::min(w.xmin, v.x());
      w.ymin = std::min(w.ymin, v.y());
      w.xmax = std::max(w.xmax, v.x());
      w.ymax = std::max(w.ymax, v.y());
    }
  }
}

}  // namespace

// The steps draw from one stream in this order (nodes, lines, pieces, then
// per piece its crossings): reordering them changes every world.
World build_world(uint64_t seed, int num_nodes) {
  DTCL_CHECK(num_nodes >= 2 && num_nodes <= 12, ErrorKind::kUsage, "synth",
             "world size must be 2..12 intersections per side, got ", num_nodes);
  SynthRng rng(mix(seed, 0x57031d));
  World w;
  w.location = "synth-town";
  const int n = num_nodes;
  place_nodes(w, rng, n);
  add_grid_lines(w, rng, n);
  cut_pieces(w, rng, n);
  add_intersection_boxes(w, n);
  for (int li = 0; li < 2 * n; ++li) {
    for (size_t pi = 0; pi < w.lines[li].pieces.size(); ++pi) {
      const RoadPiece& p = w.lines[li].pieces[pi];
      const int seg_index = add_piece_surfaces(w, li, p);
      double ua = p.u0 + (p.box0 ? 1.0 : 3.0), ub = p.u1 - (p.box1 ? 1.0 : 3.0);
      add_crossings(w, rng, li, p, seg_index, ua, ub);
      if (ub - ua < 2.0) continue;
      add_dividers(w, li, seg_index, ua, ub);
    }
  }
  set_bounds(w);
  return w;
}

}  // namespace dtcl::synth
