// shapely's `LineString.simplify(tolerance, preserve_topology=True)` (GEOS
// TopologyPreservingSimplifier), which StreamMapNet / MapTracker apply to
// their evaluation ground truth (VectorizeMap with simplify=True uses a
// tolerance of 0.2 m) before resampling it.
//
//   LineSimplifier s;                           // one per thread
//   Polyline out = s.simplify(line, 0.2);
#pragma once

#include "core/geometry/polyline.h"

namespace dtcl::eval {

class LineSimplifier {
 public:
  LineSimplifier();
  ~LineSimplifier();
  LineSimplifier(const LineSimplifier&) = delete;
  LineSimplifier& operator=(const LineSimplifier&) = delete;
  LineSimplifier(LineSimplifier&& o) noexcept;
  LineSimplifier& operator=(LineSimplifier&&) = delete;

  /// The simplified line (metres). Lines of < 2 points are returned as given.
  Polyline simplify(const Polyline& line, double tolerance) const;

 private:
  void* ctx_;  // GEOSContextHandle_t, owned
};

}  // namespace dtcl::eval
