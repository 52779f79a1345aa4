#include "core/geometry/polyline.h"

#include <cmath>

namespace dtcl {
namespace {
double seg_len(const Point2& a, const Point2& b) {
  const double dx = a.x - b.x, dy = a.y - b.y;
  return std::sqrt(dx * dx + dy * dy);
}
}  // namespace

double polyline_length(const Polyline& line) {
  double total = 0.0;
  for (size_t i = 1; i < line.size(); ++i) total += seg_len(line[i - 1], line[i]);
  return total;
}

bool is_closed(const Polyline& line) { return line.size() >= 3 && line.front() == line.back(); }

Point2 interpolate(const Polyline& line, double distance) {
  if (line.empty()) return {};
  if (distance <= 0.0 || line.size() == 1) return line.front();
  double total = 0.0;
  for (size_t i = 1; i < line.size(); ++i) {
    const Point2& p0 = line[i - 1];
    const Point2& p1 = line[i];
    const double len = seg_len(p1, p0);
    if (total + len > distance) {
      const double frac = (distance - total) / len;
      if (frac <= 0.0) return p0;
      if (frac >= 1.0) return p1;
      return {(p1.x - p0.x) * frac + p0.x, (p1.y - p0.y) * frac + p0.y};
    }
    total += len;
  }
  return line.back();
}

Polyline resample_by_arc_length(const Polyline& line, int n) {
  Polyline out;
  if (n <= 0 || line.empty()) return out;
  out.reserve(static_cast<size_t>(n));
  const double length = polyline_length(line);
  if (n == 1) {
    out.push_back(line.front());
    return out;
  }
  const double step = length / static_cast<double>(n - 1);
  for (int k = 0; k < n; ++k) {
    const double d = (k == n - 1) ? length : static_cast<double>(k) * step;
    out.push_back(interpolate(line, d));
  }
  return out;
}

}  // namespace dtcl
