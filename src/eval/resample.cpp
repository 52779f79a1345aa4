#include "eval/resample.h"

#include <cmath>

namespace dtcl::eval {

Polyline resample_linear(const Polyline& line, int n) {
  Polyline out;
  if (n <= 0 || line.empty()) return out;
  out.reserve(static_cast<size_t>(n));
  const double length = polyline_length(line);
  if (n == 1 || line.size() == 1) {
    out.assign(static_cast<size_t>(n), line.front());
    return out;
  }
  const double step = length / static_cast<double>(n - 1);
  size_t seg = 1;      // current segment [seg - 1, seg]
  double total = 0.0;  // length before the current segment
  double prev_d = 0.0;
  for (int k = 0; k < n; ++k) {
    const double d = (k == n - 1) ? length : static_cast<double>(k) * step;
    if (d <= 0.0) {  // GEOS: distances <= 0 give the first vertex
      out.push_back(line.front());
      continue;
    }
    if (d < prev_d) {  // never happens for linspace; keep the contract anyway
      seg = 1;
      total = 0.0;
    }
    prev_d = d;
    bool found = false;
    for (; seg < line.size(); ++seg) {
      const Point2& p0 = line[seg - 1];
      const Point2& p1 = line[seg];
      const double dx = p1.x - p0.x, dy = p1.y - p0.y;
      const double len = std::sqrt(dx * dx + dy * dy);
      if (total + len > d) {
        const double frac = (d - total) / len;
        if (frac <= 0.0) {
          out.push_back(p0);
        } else if (frac >= 1.0) {
          out.push_back(p1);
        } else {
          out.push_back({(p1.x - p0.x) * frac + p0.x, (p1.y - p0.y) * frac + p0.y});
        }
        found = true;
        break;
      }
      total += len;
    }
    if (!found) out.push_back(line.back());
  }
  return out;
}

}  // namespace dtcl::eval
