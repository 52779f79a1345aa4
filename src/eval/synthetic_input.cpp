#include "eval/synthetic_input.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dtcl::eval {
namespace {

// splitmix64: a fixed generator, so inputs do not depend on the standard
// library's distributions.
class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed) {}
  uint64_t next() {
    uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
  int integer(int lo, int hi) {  // inclusive
    return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1));
  }
  double normal() {  // sum of uniforms: cheap and platform independent
    double s = 0.0;
    for (int i = 0; i < 4; ++i) s += uniform(-1.0, 1.0);
    return s * 0.866;
  }

 private:
  uint64_t s_;
};

Point2 clamp_patch(Point2 p) {
  return {std::clamp(p.x, -15.0, 15.0), std::clamp(p.y, -30.0, 30.0)};
}

// A wandering open polyline of `n` vertices and about `length` metres.
Polyline random_walk(Rng& rng, int n, double length) {
  Polyline line;
  Point2 p{rng.uniform(-14.0, 14.0), rng.uniform(-29.0, 29.0)};
  double heading = rng.uniform(0.0, 6.283185307179586);
  const double step = length / std::max(1, n - 1);
  line.push_back(p);
  for (int i = 1; i < n; ++i) {
    heading += rng.uniform(-0.25, 0.25);
    p = clamp_patch({p.x + step * std::cos(heading), p.y + step * std::sin(heading)});
    line.push_back(p);
  }
  return line;
}

Polyline crossing_ring(Rng& rng) {
  const double cx = rng.uniform(-12.0, 12.0), cy = rng.uniform(-26.0, 26.0);
  const double a = rng.uniform(0.0, 3.14159), w = rng.uniform(3.0, 6.0), h = rng.uniform(8.0, 16.0);
  const double ca = std::cos(a), sa = std::sin(a);
  Polyline ring;
  const double corners[4][2] = {{-w, -h}, {w, -h}, {w, h}, {-w, h}};
  for (const auto& c : corners) {
    ring.push_back(
        clamp_patch({cx + 0.5 * (c[0] * ca - c[1] * sa), cy + 0.5 * (c[0] * sa + c[1] * ca)}));
  }
  ring.push_back(ring.front());
  return ring;
}

Polyline noisy_copy(Rng& rng, const Polyline& gt, int n, double sigma) {
  Polyline p = resample_by_arc_length(gt, n);
  const double ox = sigma * rng.normal(), oy = sigma * rng.normal();
  for (Point2& q : p)
    q = {q.x + ox + 0.5 * sigma * rng.normal(), q.y + oy + 0.5 * sigma * rng.normal()};
  if (rng.integer(0, 1) == 1) std::reverse(p.begin(), p.end());
  return p;
}

double float32_score(Rng& rng, double lo, double hi) {
  return static_cast<double>(static_cast<float>(rng.uniform(lo, hi)));
}

}  // namespace

std::vector<EvalSample> make_synthetic_eval_input(const SyntheticEvalSpec& spec) {
  Rng rng(spec.seed * 0x2545f4914f6cdd1dull + 12345);
  std::vector<EvalSample> samples(static_cast<size_t>(spec.num_samples));
  for (int s = 0; s < spec.num_samples; ++s) {
    EvalSample& out = samples[static_cast<size_t>(s)];
    char token[40];
    std::snprintf(token, sizeof(token), "synthetic-%06d", s);
    out.token = token;
    const int num_gt = rng.integer(std::max(0, spec.gts_per_sample - 5), spec.gts_per_sample + 5);
    for (int g = 0; g < num_gt; ++g) {
      MapInstance inst;
      const int kind = rng.integer(0, 9);
      if (kind < 4) {
        inst.label = 0;
        inst.points = random_walk(rng, rng.integer(2, 30), rng.uniform(5.0, 40.0));
      } else if (kind < 6) {
        inst.label = 1;
        inst.points = crossing_ring(rng);
      } else {
        inst.label = 2;
        inst.points = random_walk(rng, rng.integer(3, 60), rng.uniform(10.0, 60.0));
      }
      out.gts.push_back(std::move(inst));
    }
    // About 70 % of the GTs get a detection, some two; then clutter.
    for (const MapInstance& g : out.gts) {
      if (static_cast<int>(out.preds.size()) >= spec.preds_per_sample) break;
      if (rng.uniform(0.0, 1.0) > 0.7) continue;
      const double sigma = rng.uniform(0.05, 1.2);
      ScoredInstance p;
      p.label = rng.uniform(0.0, 1.0) < 0.05 ? rng.integer(0, 2) : g.label;
      p.score = float32_score(rng, 0.3, 0.95);
      p.points = noisy_copy(rng, g.points, spec.pred_points, sigma);
      out.preds.push_back(std::move(p));
      if (rng.uniform(0.0, 1.0) < 0.15 &&
          static_cast<int>(out.preds.size()) < spec.preds_per_sample) {
        ScoredInstance d;
        d.label = g.label;
        d.score = float32_score(rng, 0.1, 0.6);
        d.points = noisy_copy(rng, g.points, spec.pred_points, sigma * 1.5);
        out.preds.push_back(std::move(d));
      }
    }
    while (static_cast<int>(out.preds.size()) < spec.preds_per_sample) {
      ScoredInstance p;
      p.label = rng.integer(0, 2);
      p.score = float32_score(rng, 0.005, 0.35);
      p.points = random_walk(rng, spec.pred_points, rng.uniform(2.0, 30.0));
      out.preds.push_back(std::move(p));
    }
  }
  return samples;
}

}  // namespace dtcl::eval
