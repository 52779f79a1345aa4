#include "data/map/instance_targets.h"

#include <algorithm>
#include <numeric>

namespace dtcl::data::map {
namespace {

Point2 clamp(const Point2& p, const Range2d& b) {
  return {std::min(std::max(p.x, b.xmin), b.xmax), std::min(std::max(p.y, b.ymin), b.ymax)};
}

// MapTR samples every shifted copy at the distances of the *original*
// instance: linspace(0, instance.length, n).
std::vector<double> distances(double length, int n) {
  std::vector<double> d(static_cast<size_t>(n));
  const double step = n > 1 ? length / (n - 1) : 0.0;
  for (int k = 0; k < n; ++k) d[static_cast<size_t>(k)] = k * step;
  if (n > 1) d.back() = length;
  return d;
}

Polyline sample_at(const Polyline& line, const std::vector<double>& d, const Range2d& b) {
  Polyline out;
  out.reserve(d.size());
  for (double x : d) out.push_back(clamp(interpolate(line, x), b));
  return out;
}

}  // namespace

Polyline fixed_num_points(const Polyline& line, int n, const Range2d& box) {
  Polyline out = resample_by_arc_length(line, n);
  for (Point2& p : out) p = clamp(p, box);
  return out;
}

bool is_closed_instance(const Polyline& line) {
  return line.size() >= 3 && line.front() == line.back();
}

int num_orderings(const Polyline& line, bool single_direction) {
  if (single_direction) return 1;
  if (is_closed_instance(line)) return static_cast<int>(line.size()) - 1;
  return 2;
}

std::vector<Polyline> equivalent_orderings(const Polyline& line, int n, int max_orderings,
                                           const Range2d& box, std::mt19937_64& rng,
                                           bool single_direction) {
  const std::vector<double> d = distances(polyline_length(line), n);
  std::vector<Polyline> perms;
  if (single_direction) {
    perms.push_back(sample_at(line, d, box));
  } else if (is_closed_instance(line)) {
    const Polyline open(line.begin(), line.end() - 1);
    const size_t m = open.size();
    std::vector<size_t> shifts(m);
    std::iota(shifts.begin(), shifts.end(), size_t{0});
    if (static_cast<int>(m) > max_orderings) {
      // Draw max_orderings shifts without replacement (partial Fisher–Yates),
      // then keep them in shift order so a seed fixes the rows.
      for (size_t i = 0; i < static_cast<size_t>(max_orderings); ++i) {
        std::uniform_int_distribution<size_t> pick(i, m - 1);
        std::swap(shifts[i], shifts[pick(rng)]);
      }
      shifts.resize(static_cast<size_t>(max_orderings));
      std::sort(shifts.begin(), shifts.end());
    }
    Polyline rolled(m + 1);
    for (size_t s : shifts) {
      // np.roll(open, s): rolled[i] = open[(i - s) mod m], then re-close.
      for (size_t i = 0; i < m; ++i) rolled[i] = open[(i + m - s) % m];
      rolled[m] = rolled[0];
      perms.push_back(sample_at(rolled, d, box));
    }
  } else {
    Polyline fwd = sample_at(line, d, box);
    Polyline rev(fwd.rbegin(), fwd.rend());
    perms.push_back(std::move(fwd));
    perms.push_back(std::move(rev));
  }
  if (static_cast<int>(perms.size()) > max_orderings)
    perms.resize(static_cast<size_t>(max_orderings));
  while (static_cast<int>(perms.size()) < max_orderings)
    perms.emplace_back(static_cast<size_t>(n), Point2{kOrderingPadding, kOrderingPadding});
  return perms;
}

}  // namespace dtcl::data::map
