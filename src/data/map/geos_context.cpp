#include "data/map/geos_context.h"

#include <geos_c.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

#include "core/error.h"

namespace dtcl::data::map {
namespace {

// GEOS reports errors through a callback; the message is kept per context
// and thrown once the failing call returns.
struct ErrorSink {
  std::string message;
};

void on_geos_error(const char* fmt, void* user) {
  auto* sink = static_cast<ErrorSink*>(user);
  sink->message = fmt ? fmt : "unknown GEOS error";
}

thread_local ErrorSink t_sink;

}  // namespace

Geom& Geom::operator=(Geom&& o) noexcept {
  if (this != &o) {
    if (g_) GEOSGeom_destroy_r(h_, g_);
    h_ = o.h_;
    g_ = o.g_;
    o.g_ = nullptr;
  }
  return *this;
}

Geom::~Geom() {
  if (g_) GEOSGeom_destroy_r(h_, g_);
}

GeosContext::GeosContext() : h_(GEOS_init_r()) {
  GEOSContext_setErrorMessageHandler_r(h_, &on_geos_error, &t_sink);
}

GeosContext::~GeosContext() { GEOS_finish_r(h_); }

GeosContext& GeosContext::local() {
  thread_local GeosContext ctx;
  return ctx;
}

Geom GeosContext::wrap(GEOSGeometry* g, const char* what) {
  if (!g) {
    std::string msg = t_sink.message.empty() ? "operation failed" : t_sink.message;
    t_sink.message.clear();
    DTCL_FAIL(ErrorKind::kRuntime, "GEOS", what, ": ", msg);
  }
  return Geom(h_, g);
}

static GEOSCoordSequence* make_seq(GEOSContextHandle_t h, const Polyline& pts, bool close) {
  const bool add = close && !pts.empty() && pts.front() != pts.back();
  const unsigned n = static_cast<unsigned>(pts.size() + (add ? 1 : 0));
  GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h, n, 2);
  for (unsigned i = 0; i < pts.size(); ++i) GEOSCoordSeq_setXY_r(h, seq, i, pts[i].x, pts[i].y);
  if (add) GEOSCoordSeq_setXY_r(h, seq, n - 1, pts[0].x, pts[0].y);
  return seq;
}

Geom GeosContext::line_string(const Polyline& pts) {
  if (pts.size() < 2) return Geom();
  return wrap(GEOSGeom_createLineString_r(h_, make_seq(h_, pts, false)), "LineString");
}

// A ring needs three distinct vertices before closing; shapely raises for
// fewer, MapTR never sees such records.
static bool ring_ok(const Polyline& r) {
  Polyline open = r;
  if (open.size() >= 2 && open.front() == open.back()) open.pop_back();
  return open.size() >= 3;
}

Geom GeosContext::polygon(const PolygonRings& rings) {
  if (!ring_ok(rings.exterior)) return Geom();
  GEOSGeometry* shell = GEOSGeom_createLinearRing_r(h_, make_seq(h_, rings.exterior, true));
  if (!shell) return wrap(nullptr, "LinearRing");
  std::vector<GEOSGeometry*> holes;
  for (const Polyline& h : rings.holes) {
    if (!ring_ok(h)) continue;
    GEOSGeometry* r = GEOSGeom_createLinearRing_r(h_, make_seq(h_, h, true));
    if (r) holes.push_back(r);
  }
  return wrap(GEOSGeom_createPolygon_r(h_, shell, holes.empty() ? nullptr : holes.data(),
                                       static_cast<unsigned>(holes.size())),
              "Polygon");
}

Geom GeosContext::box(double xmin, double ymin, double xmax, double ymax) {
  // shapely.geometry.box(ccw=True) vertex order.
  return polygon({{{xmax, ymin}, {xmax, ymax}, {xmin, ymax}, {xmin, ymin}}, {}});
}

namespace {
// shapely.affinity.rotate(angle in degrees, origin) coefficients.
struct Affine {
  double a, b, d, e, xoff, yoff;
  Point2 apply(const Point2& p) const {
    return {a * p.x + b * p.y + xoff, d * p.x + e * p.y + yoff};
  }
};
Affine rotation_about(double angle_deg, double x0, double y0) {
  const double ang = angle_deg * M_PI / 180.0;
  double c = std::cos(ang), s = std::sin(ang);
  if (std::fabs(c) < 2.5e-16) c = 0.0;
  if (std::fabs(s) < 2.5e-16) s = 0.0;
  return {c, -s, s, c, x0 - x0 * c + y0 * s, y0 - x0 * s - y0 * c};
}
}  // namespace

Geom GeosContext::rotated_box(double cx, double cy, double patch_h, double patch_w,
                              double angle_deg) {
  const double xmin = cx - patch_w / 2.0, ymin = cy - patch_h / 2.0;
  const double xmax = cx + patch_w / 2.0, ymax = cy + patch_h / 2.0;
  const Affine r = rotation_about(angle_deg, cx, cy);
  Polyline ring{{xmax, ymin}, {xmax, ymax}, {xmin, ymax}, {xmin, ymin}, {xmax, ymin}};
  for (Point2& p : ring) p = r.apply(p);
  return polygon({ring, {}});
}

Geom GeosContext::intersection(const Geom& a, const Geom& b) {
  return wrap(GEOSIntersection_r(h_, a.get(), b.get()), "intersection");
}

Geom GeosContext::unary_union(std::vector<Geom> parts) {
  std::vector<GEOSGeometry*> raw;
  for (Geom& p : parts)
    if (p) raw.push_back(p.release());
  if (raw.empty()) return Geom();
  Geom coll = wrap(GEOSGeom_createCollection_r(h_, GEOS_GEOMETRYCOLLECTION, raw.data(),
                                               static_cast<unsigned>(raw.size())),
                   "collection");
  return wrap(GEOSUnaryUnion_r(h_, coll.get()), "unary_union");
}

Geom GeosContext::union2(const Geom& a, const Geom& b) {
  if (!a && !b) return Geom();
  if (!a) return wrap(GEOSGeom_clone_r(h_, b.get()), "clone");
  if (!b) return wrap(GEOSGeom_clone_r(h_, a.get()), "clone");
  return wrap(GEOSUnion_r(h_, a.get(), b.get()), "union");
}

Geom GeosContext::line_merge(const Geom& g) {
  return wrap(GEOSLineMerge_r(h_, g.get()), "linemerge");
}

bool GeosContext::is_valid(const Geom& g) { return g && GEOSisValid_r(h_, g.get()) == 1; }

bool GeosContext::is_empty(const Geom& g) { return !g || GEOSisEmpty_r(h_, g.get()) == 1; }

std::array<double, 4> GeosContext::bounds(const Geom& g) {
  std::array<double, 4> b{0, 0, 0, 0};
  if (is_empty(g)) return b;
  GEOSGeom_getXMin_r(h_, g.get(), &b[0]);
  GEOSGeom_getYMin_r(h_, g.get(), &b[1]);
  GEOSGeom_getXMax_r(h_, g.get(), &b[2]);
  GEOSGeom_getYMax_r(h_, g.get(), &b[3]);
  return b;
}

Polyline GeosContext::coords(const GEOSGeometry* g) {
  Polyline out;
  const GEOSCoordSequence* seq = GEOSGeom_getCoordSeq_r(h_, g);
  if (!seq) return out;
  unsigned n = 0;
  GEOSCoordSeq_getSize_r(h_, seq, &n);
  out.resize(n);
  for (unsigned i = 0; i < n; ++i) GEOSCoordSeq_getXY_r(h_, seq, i, &out[i].x, &out[i].y);
  return out;
}

static void collect_lines(GeosContext& c, const GEOSGeometry* g, std::vector<Polyline>& out) {
  GEOSContextHandle_t h = c.handle();
  const int t = GEOSGeomTypeId_r(h, g);
  if (t == GEOS_LINESTRING || t == GEOS_LINEARRING) {
    if (!GEOSisEmpty_r(h, g)) out.push_back(c.coords(g));
  } else if (t == GEOS_MULTILINESTRING || t == GEOS_GEOMETRYCOLLECTION) {
    const int n = GEOSGetNumGeometries_r(h, g);
    for (int i = 0; i < n; ++i) collect_lines(c, GEOSGetGeometryN_r(h, g, i), out);
  }
}

std::vector<Polyline> GeosContext::lines_of(const Geom& g) {
  std::vector<Polyline> out;
  if (g) collect_lines(*this, g.get(), out);
  return out;
}

static void collect_polys(GeosContext& c, const GEOSGeometry* g, std::vector<PolygonRings>& out) {
  GEOSContextHandle_t h = c.handle();
  const int t = GEOSGeomTypeId_r(h, g);
  if (t == GEOS_POLYGON) {
    if (GEOSisEmpty_r(h, g)) return;
    PolygonRings r;
    r.exterior = c.coords(GEOSGetExteriorRing_r(h, g));
    const int nh = GEOSGetNumInteriorRings_r(h, g);
    for (int i = 0; i < nh; ++i) r.holes.push_back(c.coords(GEOSGetInteriorRingN_r(h, g, i)));
    out.push_back(std::move(r));
  } else if (t == GEOS_MULTIPOLYGON || t == GEOS_GEOMETRYCOLLECTION) {
    const int n = GEOSGetNumGeometries_r(h, g);
    for (int i = 0; i < n; ++i) collect_polys(c, GEOSGetGeometryN_r(h, g, i), out);
  }
}

std::vector<PolygonRings> GeosContext::polygons_of(const Geom& g) {
  std::vector<PolygonRings> out;
  if (g) collect_polys(*this, g.get(), out);
  return out;
}

Geom GeosContext::to_local(const Geom& g, double cx, double cy, double angle_deg) {
  // shapely: rotate(g, -angle, origin=(cx, cy)) then translate by (-cx, -cy);
  // applied vertex by vertex, geometry rebuilt with the same structure.
  const Affine r = rotation_about(-angle_deg, cx, cy);
  auto tf = [&](Polyline pts) {
    for (Point2& p : pts) {
      p = r.apply(p);
      p.x = p.x - cx;
      p.y = p.y - cy;
    }
    return pts;
  };
  std::vector<PolygonRings> polys = polygons_of(g);
  std::vector<Geom> parts;
  if (!polys.empty()) {
    for (PolygonRings& pr : polys) {
      pr.exterior = tf(pr.exterior);
      for (Polyline& h : pr.holes) h = tf(h);
      parts.push_back(polygon(pr));
    }
  } else {
    for (const Polyline& l : lines_of(g)) parts.push_back(line_string(tf(l)));
  }
  std::vector<GEOSGeometry*> raw;
  for (Geom& p : parts)
    if (p) raw.push_back(p.release());
  if (raw.empty()) return Geom();
  const int type = polys.empty() ? GEOS_MULTILINESTRING : GEOS_MULTIPOLYGON;
  return wrap(GEOSGeom_createCollection_r(h_, type, raw.data(), static_cast<unsigned>(raw.size())),
              "collection");
}

double signed_area(const Polyline& ring) {
  const size_t n = ring.size();
  if (n < 3) return 0.0;
  double s = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Point2& a = ring[i];
    const Point2& b = ring[(i + 1) % n];
    s += a.x * b.y - b.x * a.y;
  }
  return 0.5 * s;
}

bool is_ccw(const Polyline& ring) { return signed_area(ring) > 0.0; }

std::vector<Polyline> clip_rings_to_box(GeosContext& g, const std::vector<Polyline>& rings,
                                        double xmin, double ymin, double xmax, double ymax) {
  std::vector<Polyline> out;
  Geom box = g.box(xmin, ymin, xmax, ymax);
  for (const Polyline& ring : rings) {
    Geom line = g.line_string(ring);
    if (!line) continue;
    Geom cut = g.intersection(line, box);
    if (g.is_empty(cut)) continue;
    if (GEOSGeomTypeId_r(g.handle(), cut.get()) == GEOS_MULTILINESTRING) cut = g.line_merge(cut);
    for (Polyline& p : g.lines_of(cut))
      if (p.size() >= 2) out.push_back(std::move(p));
  }
  return out;
}

std::vector<Polyline> polygon_contours(GeosContext& g, const Geom& polygons, double xmin,
                                       double ymin, double xmax, double ymax) {
  std::vector<Polyline> exteriors, interiors;
  for (PolygonRings& pr : g.polygons_of(polygons)) {
    Polyline ext = pr.exterior;
    if (is_ccw(ext)) std::reverse(ext.begin(), ext.end());
    exteriors.push_back(std::move(ext));
    for (Polyline& h : pr.holes) {
      if (!is_ccw(h)) std::reverse(h.begin(), h.end());
      interiors.push_back(std::move(h));
    }
  }
  std::vector<Polyline> out = clip_rings_to_box(g, exteriors, xmin, ymin, xmax, ymax);
  std::vector<Polyline> in = clip_rings_to_box(g, interiors, xmin, ymin, xmax, ymax);
  out.insert(out.end(), std::make_move_iterator(in.begin()), std::make_move_iterator(in.end()));
  return out;
}

}  // namespace dtcl::data::map
