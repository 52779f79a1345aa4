// Arc-length resampling in linear time with the exact arithmetic of
// dtcl::resample_by_arc_length (shapely/GEOS `interpolate` at numpy
// linspace distances).
//
// dtcl::resample_by_arc_length walks the polyline from its start for every
// sample (O(n * m)); the distances are non-decreasing, so the walk can
// resume where the previous sample stopped. The running length is the same
// sequence of additions, hence the same bits.
//
//   dtcl::Polyline p100 = dtcl::eval::resample_linear(raw_vertices, 100);
#pragma once

#include "core/geometry/polyline.h"

namespace dtcl::eval {

/// Bit-identical to dtcl::resample_by_arc_length(line, n).
Polyline resample_linear(const Polyline& line, int n);

}  // namespace dtcl::eval
