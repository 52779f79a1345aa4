#include "eval/buffer_gate.h"

#include <geos_c.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace dtcl::eval {
namespace {

GEOSContextHandle_t handle(void* p) { return static_cast<GEOSContextHandle_t>(p); }

// The proof keeps this far (metres) from every place where GEOS could
// differ from the ideal buffer: the buffer edge (GEOS simplifies the input
// by 1 % of the width and leaves cm-scale notches at sharp zig-zags) and the
// flat caps.
constexpr double kProofMargin = 0.25;
// Lines shorter than this always go to GEOS (degenerate buffers).
constexpr double kProofMinLength = 1.0;

}  // namespace

GateLine::~GateLine() {
  if (buffer_ != nullptr) {
    GEOSGeom_destroy_r(handle(ctx_), static_cast<GEOSGeometry*>(buffer_));
  }
}

GateLine::GateLine(GateLine&& o) noexcept
    : pts_(o.pts_), length_(o.length_), buffer_(o.buffer_), ctx_(o.ctx_) {
  o.buffer_ = nullptr;
}

double GateLine::length() const {
  if (length_ < 0.0) {
    double total = 0.0;
    const PointSet& p = *pts_;
    for (int i = 1; i < p.n; ++i) {
      const double dx = p.x[static_cast<size_t>(i)] - p.x[static_cast<size_t>(i - 1)];
      const double dy = p.y[static_cast<size_t>(i)] - p.y[static_cast<size_t>(i - 1)];
      total += std::sqrt(dx * dx + dy * dy);
    }
    length_ = total;
  }
  return length_;
}

BufferGate::BufferGate(double width, bool use_proof)
    : width_(width), use_proof_(use_proof), ctx_(GEOS_init_r()), params_(nullptr) {
  DTCL_CHECK(ctx_ != nullptr, ErrorKind::kRuntime, "GEOS", "cannot create a GEOS context");
  GEOSBufferParams* bp = GEOSBufferParams_create_r(handle(ctx_));
  // shapely's buffer(width, cap_style=flat, join_style=mitre): 16 segments per
  // quadrant, mitre limit 5.
  GEOSBufferParams_setEndCapStyle_r(handle(ctx_), bp, GEOSBUF_CAP_FLAT);
  GEOSBufferParams_setJoinStyle_r(handle(ctx_), bp, GEOSBUF_JOIN_MITRE);
  GEOSBufferParams_setMitreLimit_r(handle(ctx_), bp, 5.0);
  GEOSBufferParams_setQuadrantSegments_r(handle(ctx_), bp, 16);
  params_ = bp;
}

BufferGate::~BufferGate() {
  GEOSBufferParams_destroy_r(handle(ctx_), static_cast<GEOSBufferParams*>(params_));
  GEOS_finish_r(handle(ctx_));
}

void* BufferGate::buffer_of(const GateLine& line) {
  if (line.buffer_ != nullptr) return line.buffer_;
  GEOSContextHandle_t h = handle(ctx_);
  const PointSet& p = line.points();
  GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h, static_cast<unsigned>(p.n), 2);
  for (int i = 0; i < p.n; ++i) {
    GEOSCoordSeq_setXY_r(h, seq, static_cast<unsigned>(i), p.x[static_cast<size_t>(i)],
                         p.y[static_cast<size_t>(i)]);
  }
  GEOSGeometry* ls = GEOSGeom_createLineString_r(h, seq);
  DTCL_CHECK(ls != nullptr, ErrorKind::kRuntime, "GEOS", "cannot build a line string");
  GEOSGeometry* buf =
      GEOSBufferWithParams_r(h, ls, static_cast<GEOSBufferParams*>(params_), width_);
  GEOSGeom_destroy_r(h, ls);
  DTCL_CHECK(buf != nullptr, ErrorKind::kRuntime, "GEOS", "buffer failed");
  line.buffer_ = buf;
  line.ctx_ = ctx_;
  ++stats_.buffers;
  return buf;
}

// A vertex v of `from` lies in buffer(into) when the nearest point of `into`
// to v is not one of its end points and is within the width: then v is in
// the rectangle of a segment or in the join wedge of an inner vertex. If the
// nearest *vertex* of `into` is strictly closer than both end vertices, the
// nearest point cannot be an end point. v itself lies on `from`, hence in
// buffer(from) (a line of positive length lies inside its buffer), so the
// two buffers share a neighbourhood of v.
bool BufferGate::proved_by_vertex(const GateLine& from, const GateLine& into) const {
  const PointSet& a = from.points();
  const PointSet& b = into.points();
  const double reach = width_ - kProofMargin;
  const double reach2 = reach * reach;
  const int nb = b.n;
  for (int j = 0; j < a.n; ++j) {
    const double vx = a.x[static_cast<size_t>(j)], vy = a.y[static_cast<size_t>(j)];
    double best = HUGE_VAL;
    int best_i = -1;
    for (int i = 0; i < nb; ++i) {
      const double dx = vx - b.x[static_cast<size_t>(i)], dy = vy - b.y[static_cast<size_t>(i)];
      const double d2 = dx * dx + dy * dy;
      if (d2 < best) {
        best = d2;
        best_i = i;
      }
    }
    if (best > reach2 || best_i <= 0 || best_i >= nb - 1) continue;
    auto dist_to = [&](int i) {
      const double dx = vx - b.x[static_cast<size_t>(i)], dy = vy - b.y[static_cast<size_t>(i)];
      return std::sqrt(dx * dx + dy * dy);
    };
    const double d_best = std::sqrt(best);
    if (d_best + kProofMargin < std::min(dist_to(0), dist_to(nb - 1))) return true;
  }
  return false;
}

bool BufferGate::intersects(const GateLine& a, const GateLine& b) {
  ++stats_.calls;
  if (use_proof_ && a.length() >= kProofMinLength && b.length() >= kProofMinLength &&
      (proved_by_vertex(a, b) || proved_by_vertex(b, a))) {
    ++stats_.proved;
    return true;
  }
  ++stats_.geos;
  GEOSContextHandle_t h = handle(ctx_);
  const auto* ga = static_cast<const GEOSGeometry*>(buffer_of(a));
  const auto* gb = static_cast<const GEOSGeometry*>(buffer_of(b));
  if (GEOSisEmpty_r(h, ga) == 1 || GEOSisEmpty_r(h, gb) == 1) return false;
  const char r = GEOSIntersects_r(h, ga, gb);
  DTCL_CHECK(r != 2, ErrorKind::kRuntime, "GEOS", "intersects failed");
  return r == 1;
}

}  // namespace dtcl::eval
