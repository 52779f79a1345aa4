#include "data/av2/av2_gt.h"

#include <geos_c.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "data/av2/av2_lane_paths.h"
#include "data/map/geos_context.h"

namespace dtcl::data::av2 {

namespace {

using map::Geom;
using map::GeosContext;
using map::PolygonRings;

Polyline flat(const Polyline3& l) {
  Polyline out;
  out.reserve(l.size());
  for (const auto& p : l) out.push_back({p.x(), p.y()});
  return out;
}

// z of the closest point (in x, y) of `src` to p: clipping is 2-D, so the
// vertices GEOS creates get their height from the element they lie on.
double height_at(const Polyline3& src, const Point2& p) {
  double best = std::numeric_limits<double>::infinity(), z = src.empty() ? 0.0 : src[0].z();
  for (size_t i = 0; i + 1 < src.size(); ++i) {
    const Eigen::Vector2d a = src[i].head<2>(), b = src[i + 1].head<2>();
    const Eigen::Vector2d d = b - a, q(p.x, p.y);
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((q - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (a + t * d - q).squaredNorm();
    if (dist < best) {
      best = dist;
      z = src[i].z() + t * (src[i + 1].z() - src[i].z());
    }
  }
  return z;
}

class EgoTransform {
 public:
  explicit EgoTransform(const Pose3& ego2city) : city2ego_(ego2city.inverse()) {}
  Polyline apply(const Polyline& city, const std::vector<const Polyline3*>& sources) const {
    Polyline out;
    out.reserve(city.size());
    for (const Point2& p : city) {
      double z = 0.0, best = std::numeric_limits<double>::infinity();
      for (const Polyline3* s : sources) {
        // The source nearest to the vertex gives its height.
        double zs = height_at(*s, p);
        double d = nearest_sq(*s, p);
        if (d < best) {
          best = d;
          z = zs;
        }
      }
      Eigen::Vector3d e = city2ego_ * Eigen::Vector3d(p.x, p.y, z);
      out.push_back({e.x(), e.y()});
    }
    return out;
  }

 private:
  static double nearest_sq(const Polyline3& src, const Point2& p) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i + 1 < src.size(); ++i) {
      const Eigen::Vector2d a = src[i].head<2>(), d = src[i + 1].head<2>() - a;
      const Eigen::Vector2d q(p.x, p.y);
      const double len2 = d.squaredNorm();
      const double t = len2 > 0 ? std::clamp((q - a).dot(d) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (a + t * d - q).squaredNorm());
    }
    return best;
  }
  Pose3 city2ego_;
};

std::vector<Polyline> dividers(GeosContext& g, const Av2Map& m, const Geom& patch,
                               const EgoTransform& tf) {
  std::vector<Geom> parts;
  for (const auto& [id, lane] : m.lanes) {
    const std::pair<const Polyline3*, const std::string*> sides[] = {
        {&lane.left_boundary, &lane.left_mark_type}, {&lane.right_boundary, &lane.right_mark_type}};
    for (const auto& [line3, mark] : sides) {
      if (*mark == "NONE" || line3->size() < 2) continue;
      Geom line = g.line_string(flat(*line3));
      if (!line) continue;
      Geom cut = g.intersection(line, patch);
      if (g.is_empty(cut)) continue;
      for (const Polyline& piece : g.lines_of(cut)) {
        Geom ego = g.line_string(tf.apply(piece, {line3}));
        if (ego) parts.push_back(std::move(ego));
      }
    }
  }
  if (parts.empty()) return {};
  Geom merged = g.unary_union(std::move(parts));
  // Line-merge until the number of parts stops changing (MapTR main).
  size_t count = g.lines_of(merged).size();
  for (;;) {
    Geom next = g.line_merge(merged);
    size_t n = g.lines_of(next).size();
    merged = std::move(next);
    if (n == count) break;
    count = n;
  }
  std::vector<Polyline> out;
  for (Polyline& l : g.lines_of(merged)) {
    if (l.size() >= 2) out.push_back(std::move(l));
  }
  return out;
}

// Clips a city-frame polygon to the patch and maps every ring to ego.
std::vector<Geom> polygon_to_ego(GeosContext& g, const Polyline3& ring3, const Geom& patch,
                                 const EgoTransform& tf) {
  std::vector<Geom> out;
  Geom poly = g.polygon({flat(ring3), {}});
  if (!poly || !g.is_valid(poly)) return out;
  Geom cut = g.intersection(poly, patch);
  if (g.is_empty(cut)) return out;
  for (PolygonRings& pr : g.polygons_of(cut)) {
    PolygonRings ego;
    ego.exterior = tf.apply(pr.exterior, {&ring3});
    for (const Polyline& h : pr.holes) ego.holes.push_back(tf.apply(h, {&ring3}));
    Geom e = g.polygon(ego);
    if (e) out.push_back(std::move(e));
  }
  return out;
}

// ---- MapTRv2 rules ------------------------------------------------------------

bool intersects(GeosContext& g, const Geom& a, const Geom& b) {
  const char r = GEOSIntersects_r(g.handle(), a.get(), b.get());
  DTCL_CHECK(r != 2, ErrorKind::kRuntime, "GEOS", "GEOSIntersects failed");
  return r == 1;
}

double area(GeosContext& g, const Geom& a) {
  double v = 0.0;
  if (!a || GEOSArea_r(g.handle(), a.get(), &v) == 0) return 0.0;
  return v;
}

Geom owned(GeosContext& g, GEOSGeometry* p, const char* what) {
  DTCL_CHECK(p != nullptr, ErrorKind::kRuntime, "GEOS", what, " failed");
  return Geom(g.handle(), p);
}

// simplify(0.2) → clip to the patch → ego → drop lines whose 1 m buffer
// (flat caps, mitre joins with limit 5, as shapely's buffer(1, cap_style=flat,
// join_style=mitre)) has IoU >= 0.9 with an earlier kept line's.
std::vector<Polyline> paths_to_ego(GeosContext& g, const std::vector<Polyline3>& paths,
                                   const Geom& patch, const EgoTransform& tf) {
  std::vector<Polyline> out;
  std::vector<Geom> kept;
  for (const Polyline3& path : paths) {
    Geom line = g.line_string(flat(path));
    if (!line) continue;
    Geom simple = owned(g, GEOSTopologyPreserveSimplify_r(g.handle(), line.get(), 0.2),
                        "GEOSTopologyPreserveSimplify");
    Geom cut = g.intersection(simple, patch);
    if (g.is_empty(cut)) continue;
    for (const Polyline& piece : g.lines_of(cut)) {
      Polyline ego = tf.apply(piece, {&path});
      Geom e = g.line_string(ego);
      if (!e) continue;
      Geom buf = owned(g,
                       GEOSBufferWithStyle_r(g.handle(), e.get(), 1.0, 16, GEOSBUF_CAP_FLAT,
                                             GEOSBUF_JOIN_MITRE, 5.0),
                       "GEOSBuffer");
      bool duplicate = false;
      for (const Geom& k : kept) {
        if (!intersects(g, buf, k)) continue;
        const double inter = area(g, g.intersection(buf, k));
        const double uni = area(g, g.union2(buf, k));
        if (uni > 0.0 && inter / uni >= 0.9) {
          duplicate = true;
          break;
        }
      }
      if (duplicate) continue;
      kept.push_back(std::move(buf));
      out.push_back(std::move(ego));
    }
  }
  return out;
}

// MapTRv2's nearby lanes: those whose polygon is valid and meets the
// patch, in file order.
std::vector<const LaneSegment*> nearby_lanes(GeosContext& g, const Av2Map& m, const Geom& patch) {
  std::vector<const LaneSegment*> out;
  for (const LaneSegment* lane : m.lanes_in_file_order()) {
    const Polyline3 ring = lane->polygon();
    if (ring.size() < 4) continue;
    Geom poly = g.polygon({flat(ring), {}});
    if (poly && g.is_valid(poly) && intersects(g, poly, patch)) out.push_back(lane);
  }
  return out;
}

// Dividers: the paths of the LEFT list, then those of the RIGHT list
// (av2_lane_paths.h), simplified, clipped, de-duplicated.
std::vector<Polyline> dividers_v2(GeosContext& g, const Av2Map& m, const Geom& patch,
                                  const EgoTransform& tf) {
  const DividerCandidates c = maptrv2_divider_candidates(nearby_lanes(g, m, patch));
  std::vector<Polyline3> paths = maptrv2_paths(c.left);
  for (Polyline3& p : maptrv2_paths(c.right)) paths.push_back(std::move(p));
  return paths_to_ego(g, paths, patch, tf);
}

// Centrelines: every nearby lane (intersections included), one graph.
std::vector<Polyline> centerlines_v2(GeosContext& g, const Av2Map& m, const Geom& patch,
                                     const EgoTransform& tf) {
  std::vector<PathLine> lines;
  for (const LaneSegment* lane : nearby_lanes(g, m, patch)) {
    lines.push_back({lane->id, lane->centerline(10), lane->predecessors, lane->successors});
  }
  return paths_to_ego(g, maptrv2_paths(lines), patch, tf);
}

// Unit direction of the longest side of the minimum rotated rectangle.
Eigen::Vector2d main_direction(GeosContext& g, const Geom& poly) {
  Geom rect = owned(g, GEOSMinimumRotatedRectangle_r(g.handle(), poly.get()),
                    "GEOSMinimumRotatedRectangle");
  std::vector<Polyline> rings;
  for (const PolygonRings& pr : g.polygons_of(rect)) rings.push_back(pr.exterior);
  if (rings.empty()) rings = g.lines_of(rect);
  Eigen::Vector2d best(1.0, 0.0);
  double best_len = -1.0;
  for (const Polyline& r : rings) {
    for (size_t i = 0; i + 1 < r.size(); ++i) {
      const Eigen::Vector2d d(r[i + 1].x - r[i].x, r[i + 1].y - r[i].y);
      if (d.norm() > best_len) {
        best_len = d.norm();
        best = d;
      }
    }
  }
  return best_len > 0.0 ? Eigen::Vector2d(best / best_len) : best;
}

std::vector<Polyline> crossings_v2(GeosContext& g, const Av2Map& m, const Geom& patch,
                                   const EgoTransform& tf, double xmin, double ymin, double xmax,
                                   double ymax) {
  std::vector<Geom> polys;
  for (const auto& [id, pc] : m.crossings) {
    for (Geom& p : polygon_to_ego(g, pc.polygon(), patch, tf)) polys.push_back(std::move(p));
  }
  // Greedy merge: a crossing joins the first earlier one it overlaps and is
  // parallel to; repeat until nothing merges.
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < polys.size() && !changed; ++i) {
      for (size_t j = i + 1; j < polys.size(); ++j) {
        if (!intersects(g, polys[i], polys[j])) continue;
        const double c = std::fabs(main_direction(g, polys[i]).dot(main_direction(g, polys[j])));
        if (1.0 - c >= 0.01) continue;
        polys[i] = g.union2(polys[i], polys[j]);
        polys.erase(polys.begin() + static_cast<std::ptrdiff_t>(j));
        changed = true;
        break;
      }
    }
  }
  std::vector<Polyline> out;
  Geom box = g.box(xmin + 0.2, ymin + 0.2, xmax - 0.2, ymax - 0.2);
  for (const Geom& p : polys) {
    for (PolygonRings& pr : g.polygons_of(p)) {
      Polyline ring = pr.exterior;
      if (!map::is_ccw(ring)) std::reverse(ring.begin(), ring.end());
      if (ring.size() >= 2 && !(ring.front() == ring.back())) ring.push_back(ring.front());
      Geom line = g.line_string(ring);
      if (!line) continue;
      Geom cut = g.intersection(line, box);
      if (g.is_empty(cut)) continue;
      std::vector<Polyline> pieces = g.lines_of(g.line_merge(cut));
      Polyline joined;
      for (const Polyline& piece : pieces) joined.insert(joined.end(), piece.begin(), piece.end());
      if (joined.size() >= 2) out.push_back(std::move(joined));
    }
  }
  return out;
}

}  // namespace

Av2GtRules parse_av2_gt_rules(const std::string& name, const std::string& key) {
  if (name == "maptrv2") return Av2GtRules::kMapTRv2;
  if (name == "maptr") return Av2GtRules::kMapTR;
  throw Error(ErrorKind::kConfig, key, "expected 'maptrv2' or 'maptr', got '" + name + "'");
}

std::vector<MapInstance> extract_av2_gt(const Av2Map& map, const Pose3& ego2city,
                                        const Av2GtOptions& opt) {
  DTCL_CHECK(opt.range.size() == 4, ErrorKind::kConfig, "data.pc_range", "expected 4 values, got ",
             opt.range.size());
  const double xmin = opt.range[0], ymin = opt.range[1], xmax = opt.range[2], ymax = opt.range[3];
  GeosContext& g = GeosContext::local();
  const double yaw_deg = ego2city.yaw() * 180.0 / M_PI;
  // The patch is centred on the ego; an off-centre range shifts it.
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  const Eigen::Vector3d c = ego2city * Eigen::Vector3d(cx, cy, 0.0);
  Geom patch = g.rotated_box(c.x(), c.y(), ymax - ymin, xmax - xmin, yaw_deg);
  EgoTransform tf(ego2city);

  std::vector<MapInstance> out;
  auto emit = [&](int label, std::vector<Polyline> lines) {
    for (Polyline& l : lines) out.push_back({label, std::move(l)});
  };
  const bool v2 = opt.rules == Av2GtRules::kMapTRv2;
  for (size_t k = 0; k < opt.classes.size(); ++k) {
    const int label = static_cast<int>(k);
    const std::string& name = opt.classes[k];
    if (v2 && name == "divider") {
      emit(label, dividers_v2(g, map, patch, tf));
    } else if (v2 && name == "ped_crossing") {
      emit(label, crossings_v2(g, map, patch, tf, xmin, ymin, xmax, ymax));
    } else if (v2 && name == "centerline") {
      emit(label, centerlines_v2(g, map, patch, tf));
    } else if (name == "divider") {
      emit(label, dividers(g, map, patch, tf));
    } else if (name == "ped_crossing") {
      // Each crossing on its own (no union), ring ∩ box enlarged by 0.2 m.
      for (const auto& [id, pc] : map.crossings) {
        for (Geom& poly : polygon_to_ego(g, pc.polygon(), patch, tf)) {
          emit(label,
               map::polygon_contours(g, poly, xmin - 0.2, ymin - 0.2, xmax + 0.2, ymax + 0.2));
        }
      }
    } else if (name == "boundary") {
      std::vector<Geom> polys;
      for (const auto& [id, area] : map.areas) {
        for (Geom& p : polygon_to_ego(g, area.boundary, patch, tf)) polys.push_back(std::move(p));
      }
      if (polys.empty()) continue;
      Geom u = g.unary_union(std::move(polys));
      emit(label, map::polygon_contours(g, u, xmin + 0.2, ymin + 0.2, xmax - 0.2, ymax - 0.2));
    }
  }
  return out;
}

}  // namespace dtcl::data::av2
