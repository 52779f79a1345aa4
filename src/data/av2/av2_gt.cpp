#include "data/av2/av2_gt.h"

#include <geos_c.h>

#include <cmath>
#include <limits>

#include "core/error.h"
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

}  // namespace

std::vector<MapInstance> extract_av2_gt(const Av2Map& map, const Pose3& ego2city,
                                        const Av2GtOptions& opt) {
  DTCL_CHECK(opt.range.size() == 4, ErrorKind::kConfig, "data.pc_range",
             "expected 4 values, got ", opt.range.size());
  const double xmin = opt.range[0], ymin = opt.range[1], xmax = opt.range[2],
               ymax = opt.range[3];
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
  for (size_t k = 0; k < opt.classes.size(); ++k) {
    const int label = static_cast<int>(k);
    const std::string& name = opt.classes[k];
    if (name == "divider") {
      emit(label, dividers(g, map, patch, tf));
    } else if (name == "ped_crossing") {
      // Each crossing on its own (no union), ring ∩ box enlarged by 0.2 m.
      for (const auto& [id, pc] : map.crossings) {
        for (Geom& poly : polygon_to_ego(g, pc.polygon(), patch, tf)) {
          emit(label, map::polygon_contours(g, poly, xmin - 0.2, ymin - 0.2, xmax + 0.2,
                                            ymax + 0.2));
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
