#include "eval/chamfer.h"

#include <algorithm>
#include <cmath>

#include "eval/numpy_sum.h"

namespace dtcl::eval {
namespace {

// Two doubles in one GCC vector: the compiler maps it to SSE2 lanes.
// Only min, sub, mul and add are used, each exactly rounded like the scalar
// code (no fused multiply-add: the build does not enable FMA), so the squared
// distances equal scipy's (dx*dx + dy*dy) bit for bit.
typedef double V2 __attribute__((vector_size(16)));

// Far-away padding: its squared distance (~1e200) never wins a minimum.
constexpr double kPad = 1e100;

inline V2 load2(const double* p) {
  V2 v;
  __builtin_memcpy(&v, p, sizeof(V2));
  return v;
}
inline void store2(double* p, V2 v) { __builtin_memcpy(p, &v, sizeof(V2)); }
inline V2 vmin(V2 a, V2 b) { return a < b ? a : b; }

double point_bbox_distance(double px, double py, const PointSet& s) {
  const double dx = std::max(std::max(s.min_x - px, 0.0), px - s.max_x);
  const double dy = std::max(std::max(s.min_y - py, 0.0), py - s.max_y);
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace

PointSet::PointSet(const Polyline& line) : n(static_cast<int>(line.size())) {
  const size_t padded = (line.size() + 3) / 4 * 4;
  x.assign(padded, kPad);
  y.assign(padded, kPad);
  if (line.empty()) return;
  min_x = max_x = line[0].x;
  min_y = max_y = line[0].y;
  for (size_t i = 0; i < line.size(); ++i) {
    x[i] = line[i].x;
    y[i] = line[i].y;
    min_x = std::min(min_x, line[i].x);
    max_x = std::max(max_x, line[i].x);
    min_y = std::min(min_y, line[i].y);
    max_y = std::max(max_y, line[i].y);
  }
}

double chamfer_distance(const PointSet& a, const PointSet& b) {
  return chamfer_distance_within(a, b, HUGE_VAL);
}

double chamfer_distance_within(const PointSet& a, const PointSet& b, double limit) {
  const int na = a.n;
  // CD >= (sum of the row minima so far) / na / 2: once that exceeds the
  // limit (with slack for the running sum's rounding) the pair is out.
  const double stop = std::isfinite(limit) ? (limit + 1e-9) * 2.0 * na : HUGE_VAL;
  double partial = 0.0;
  const size_t nb2 = b.x.size() / 2;
  // row_min[i] = min_j d2(a_i, b_j); col_min[j] = min_i d2(a_i, b_j).
  // sqrt is monotone and correctly rounded, so sqrt(min d2) == min sqrt(d2):
  // one square root per point instead of one per pair.
  double row_min[512];
  double col_min_stack[512];
  std::vector<double> row_heap, col_heap;
  double* rmin = row_min;
  double* cmin = col_min_stack;
  if (na > 512 || b.x.size() > 512) {
    row_heap.resize(static_cast<size_t>(na));
    col_heap.resize(b.x.size());
    rmin = row_heap.data();
    cmin = col_heap.data();
  }
  const V2 inf = {HUGE_VAL, HUGE_VAL};
  for (size_t k = 0; k < nb2; ++k) store2(cmin + 2 * k, inf);
  for (int i = 0; i < na; ++i) {
    const double px = a.x[static_cast<size_t>(i)], py = a.y[static_cast<size_t>(i)];
    const V2 vx = {px, px}, vy = {py, py};
    V2 acc = inf;
    for (size_t k = 0; k < nb2; ++k) {
      const V2 dx = vx - load2(b.x.data() + 2 * k);
      const V2 dy = vy - load2(b.y.data() + 2 * k);
      const V2 d2 = dx * dx + dy * dy;
      acc = vmin(acc, d2);
      store2(cmin + 2 * k, vmin(load2(cmin + 2 * k), d2));
    }
    rmin[i] = std::sqrt(std::min(acc[0], acc[1]));
    partial += rmin[i];
    if (partial > stop) return HUGE_VAL;
  }
  for (int j = 0; j < b.n; ++j) cmin[j] = std::sqrt(cmin[j]);
  const double ab = numpy_mean(rmin, static_cast<size_t>(na));
  const double ba = numpy_mean(cmin, static_cast<size_t>(b.n));
  return (ba + ab) / 2.0;
}

double chamfer_lower_bound(const PointSet& a, const PointSet& b) {
  double sa = 0.0, sb = 0.0;
  for (int i = 0; i < a.n; ++i) {
    sa += point_bbox_distance(a.x[static_cast<size_t>(i)], a.y[static_cast<size_t>(i)], b);
  }
  for (int j = 0; j < b.n; ++j) {
    sb += point_bbox_distance(b.x[static_cast<size_t>(j)], b.y[static_cast<size_t>(j)], a);
  }
  return (sa / a.n + sb / b.n) / 2.0;
}

double bbox_distance(const PointSet& a, const PointSet& b) {
  const double dx = std::max(std::max(a.min_x - b.max_x, b.min_x - a.max_x), 0.0);
  const double dy = std::max(std::max(a.min_y - b.max_y, b.min_y - a.max_y), 0.0);
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace dtcl::eval
