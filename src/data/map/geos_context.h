// RAII wrappers over the thread-safe GEOS C API (`GEOS*_r`) and the clipping
// helpers the ground-truth extractors share (nuScenes, Argoverse 2, the
// synthetic world). Plain C++ (no torch).
//
// Every thread uses its own context (`GeosContext::local()`); geometries
// created in one context must only be used with that context.
//
//   auto& g = dtcl::data::map::GeosContext::local();
//   Geom line = g.line_string({{0, 0}, {10, 0}});
//   Geom box = g.box(-5, -1, 5, 1);
//   for (const Polyline& piece : g.lines_of(g.intersection(line, box))) { ... }
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "core/geometry/polyline.h"

typedef struct GEOSContextHandle_HS* GEOSContextHandle_t;
typedef struct GEOSGeom_t GEOSGeometry;

namespace dtcl::data::map {

class GeosContext;

/// An owned GEOS geometry (destroyed with its context's handle). Move-only;
/// an empty Geom (get() == nullptr) stands for "no geometry".
class Geom {
 public:
  Geom() = default;
  Geom(GEOSContextHandle_t h, GEOSGeometry* g) : h_(h), g_(g) {}
  Geom(Geom&& o) noexcept : h_(o.h_), g_(o.g_) { o.g_ = nullptr; }
  Geom& operator=(Geom&& o) noexcept;
  Geom(const Geom&) = delete;
  Geom& operator=(const Geom&) = delete;
  ~Geom();
  GEOSGeometry* get() const { return g_; }
  /// Gives up ownership (for GEOS calls that take it, e.g. collections).
  GEOSGeometry* release() {
    GEOSGeometry* g = g_;
    g_ = nullptr;
    return g;
  }
  explicit operator bool() const { return g_ != nullptr; }

 private:
  GEOSContextHandle_t h_ = nullptr;
  GEOSGeometry* g_ = nullptr;
};

/// A polygon as vertex rings: exterior plus holes (rings need not be closed;
/// the builders close them).
struct PolygonRings {
  Polyline exterior;
  std::vector<Polyline> holes;
};

/// One GEOS context handle. Errors reported by GEOS are thrown as
/// dtcl::Error(kRuntime, "GEOS", message).
class GeosContext {
 public:
  GeosContext();
  ~GeosContext();
  GeosContext(const GeosContext&) = delete;
  GeosContext& operator=(const GeosContext&) = delete;

  /// The calling thread's context (created on first use).
  static GeosContext& local();
  GEOSContextHandle_t handle() const { return h_; }

  // ---- builders -----------------------------------------------------------
  /// LineString through `pts` (>= 2 points; fewer → empty Geom).
  Geom line_string(const Polyline& pts);
  /// Polygon from an exterior and holes; rings are closed if needed; rings
  /// with < 3 distinct vertices are dropped (an invalid exterior → empty Geom).
  Geom polygon(const PolygonRings& rings);
  /// Axis-aligned rectangle [xmin, xmax] × [ymin, ymax].
  Geom box(double xmin, double ymin, double xmax, double ymax);
  /// MapTR's patch (`get_patch_coord`): a box of size patch_w (x) × patch_h
  /// (y) centred at (cx, cy), rotated counter-clockwise by `angle_deg`.
  Geom rotated_box(double cx, double cy, double patch_h, double patch_w, double angle_deg);

  // ---- operations (all return new geometries) --------------------------------
  Geom intersection(const Geom& a, const Geom& b);
  /// Union of all geometries (GEOSUnaryUnion of their collection); empty
  /// input → empty Geom.
  Geom unary_union(std::vector<Geom> parts);
  Geom union2(const Geom& a, const Geom& b);
  /// GEOSLineMerge (shapely `ops.linemerge`).
  Geom line_merge(const Geom& g);
  /// `p_out = R(-angle) · (p - c)`: MapTR's global → local patch transform
  /// (shapely rotate about the centre by -angle, then translate by -c).
  Geom to_local(const Geom& g, double cx, double cy, double angle_deg);
  bool is_valid(const Geom& g);
  bool is_empty(const Geom& g);
  /// Bounding box [xmin, ymin, xmax, ymax] (empty geometry → all zero).
  std::array<double, 4> bounds(const Geom& g);

  // ---- extraction -------------------------------------------------------------
  /// Every LineString / LinearRing part of `g` (recursing into collections),
  /// as vertex lists in GEOS order. Points / polygons are skipped.
  std::vector<Polyline> lines_of(const Geom& g);
  /// Every Polygon part of `g` as rings (GEOS vertex order).
  std::vector<PolygonRings> polygons_of(const Geom& g);
  /// Vertex list of a LineString / LinearRing.
  Polyline coords(const GEOSGeometry* g);

 private:
  Geom wrap(GEOSGeometry* g, const char* what);
  GEOSContextHandle_t h_;
};

/// Signed area of a ring (shoelace; > 0 ⇔ counter-clockwise). The ring may
/// or may not repeat its first vertex.
double signed_area(const Polyline& ring);
/// True when the ring is counter-clockwise (shapely `LinearRing.is_ccw`).
bool is_ccw(const Polyline& ring);

/// Clips every ring to the axis-aligned box [xmin, xmax] × [ymin, ymax] (as a
/// LineString ∩ box), line-merges multi-part results and returns the pieces:
/// MapTR's `poly_geoms_to_vectors` / `ped_poly_geoms_to_instances` tail.
std::vector<Polyline> clip_rings_to_box(GeosContext& g, const std::vector<Polyline>& rings,
                                        double xmin, double ymin, double xmax, double ymax);

/// MapTR boundary / crossing normalisation of a union result: exteriors made
/// clockwise, holes counter-clockwise, each ring clipped to the box
/// (enlarged or shrunk by the caller), line-merged, exploded to polylines.
/// Exteriors come first (in GEOS order), then holes (MapTR order).
std::vector<Polyline> polygon_contours(GeosContext& g, const Geom& polygons, double xmin,
                                       double ymin, double xmax, double ymax);

}  // namespace dtcl::data::map
