#include "eval/consistency/line_simplify.h"

#include <geos_c.h>

#include "core/error.h"

namespace dtcl::eval {

LineSimplifier::LineSimplifier() : ctx_(GEOS_init_r()) {}

LineSimplifier::~LineSimplifier() {
  if (ctx_) GEOS_finish_r(static_cast<GEOSContextHandle_t>(ctx_));
}

LineSimplifier::LineSimplifier(LineSimplifier&& o) noexcept : ctx_(o.ctx_) { o.ctx_ = nullptr; }

Polyline LineSimplifier::simplify(const Polyline& line, double tolerance) const {
  if (line.size() < 2) return line;
  auto ctx = static_cast<GEOSContextHandle_t>(ctx_);
  GEOSCoordSequence* seq = GEOSCoordSeq_create_r(ctx, static_cast<unsigned>(line.size()), 2);
  for (size_t i = 0; i < line.size(); ++i) {
    GEOSCoordSeq_setXY_r(ctx, seq, static_cast<unsigned>(i), line[i].x, line[i].y);
  }
  GEOSGeometry* g = GEOSGeom_createLineString_r(ctx, seq);
  DTCL_CHECK(g != nullptr, ErrorKind::kRuntime, "simplify", "GEOS could not build a line");
  GEOSGeometry* s = GEOSTopologyPreserveSimplify_r(ctx, g, tolerance);
  GEOSGeom_destroy_r(ctx, g);
  DTCL_CHECK(s != nullptr, ErrorKind::kRuntime, "simplify", "GEOS could not simplify a line");
  Polyline out;
  const GEOSCoordSequence* cs = GEOSGeom_getCoordSeq_r(ctx, s);
  unsigned n = 0;
  if (cs != nullptr && GEOSCoordSeq_getSize_r(ctx, cs, &n) && n > 0) {
    out.resize(n);
    for (unsigned i = 0; i < n; ++i) GEOSCoordSeq_getXY_r(ctx, cs, i, &out[i].x, &out[i].y);
  }
  GEOSGeom_destroy_r(ctx, s);
  return out.size() >= 2 ? out : line;
}

}  // namespace dtcl::eval
