#include "eval/chamfer_ap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "core/parallel_for.h"
#include "core/stopwatch.h"
#include "core/str_format.h"
#include "eval/buffer_gate.h"
#include "eval/chamfer.h"
#include "eval/numpy_sum.h"
#include "eval/resample.h"

namespace dtcl::eval {
namespace {

// A pair is skipped when a lower bound of its distance exceeds the largest
// threshold by more than this (guards the bound's own rounding).
constexpr double kBoundSlack = 1e-9;
constexpr size_t kMaxThresholds = 32;  // TP flags are bits of a uint32_t

struct PredResult {
  double score;
  uint32_t tp_bits;  // bit t set: TP at thresholds[t]
};

struct SampleResult {
  std::vector<std::vector<PredResult>> per_class;  // input order within the class
  std::vector<int64_t> num_gts;
  EvalCounters counters;
};

bool finite_line(const Polyline& line) {
  for (const Point2& p : line) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  }
  return true;
}

// Indices 0..n-1 by descending score, ties in input order.
std::vector<int> order_by_score(const std::vector<double>& scores) {
  std::vector<int> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return scores[static_cast<size_t>(a)] > scores[static_cast<size_t>(b)];
  });
  return order;
}

// The sample's GT lines per class, resampled to opt.num_sample_points;
// labels outside the classes are counted and skipped.
std::vector<std::vector<PointSet>> class_gts(const EvalSample& s, const EvalOptions& opt,
                                             EvalCounters& counters) {
  const int num_classes = static_cast<int>(opt.class_names.size());
  std::vector<std::vector<PointSet>> gts(static_cast<size_t>(num_classes));
  for (const MapInstance& g : s.gts) {
    if (g.label < 0 || g.label >= num_classes) {
      ++counters.ignored_labels;
      continue;
    }
    DTCL_CHECK(g.points.size() >= 2, ErrorKind::kData, s.token, "a GT instance of class ",
               opt.class_names[static_cast<size_t>(g.label)], " has ", g.points.size(),
               " point(s); GT lines need at least 2");
    DTCL_CHECK(finite_line(g.points), ErrorKind::kData, s.token,
               "a GT instance has a non-finite coordinate");
    gts[static_cast<size_t>(g.label)].emplace_back(
        resample_linear(g.points, opt.num_sample_points));
  }
  return gts;
}

// The sample's predictions per class (resampled unless kept presampled) and
// their scores; bad labels and lines of < 2 points are counted and skipped.
void class_preds(const EvalSample& s, const EvalOptions& opt, EvalCounters& counters,
                 std::vector<std::vector<PointSet>>& preds,
                 std::vector<std::vector<double>>& scores) {
  const int num_classes = static_cast<int>(opt.class_names.size());
  const int n_pts = opt.num_sample_points;
  preds.assign(static_cast<size_t>(num_classes), {});
  scores.assign(static_cast<size_t>(num_classes), {});
  for (const ScoredInstance& p : s.preds) {
    if (p.label < 0 || p.label >= num_classes) {
      ++counters.ignored_labels;
      continue;
    }
    if (p.points.size() < 2) {  // MapTR drops these silently: not a detection
      ++counters.dropped_preds;
      continue;
    }
    DTCL_CHECK(finite_line(p.points) && std::isfinite(p.score), ErrorKind::kData, s.token,
               "a prediction has a non-finite coordinate or score");
    const auto c = static_cast<size_t>(p.label);
    if (opt.keep_presampled_predictions && static_cast<int>(p.points.size()) == n_pts) {
      preds[c].emplace_back(p.points);
    } else {
      preds[c].emplace_back(resample_linear(p.points, n_pts));
    }
    scores[c].push_back(p.score);
  }
}

// Best GT per prediction, fixed up front (MapTR's argmax of -CD, lowest GT
// index on ties, whether or not the GT gets taken later): best_gt[k] = -1
// when no GT is within t_max and through the buffer gate.
void best_gts(const std::vector<PointSet>& p, const std::vector<PointSet>& g, double t_max,
              BufferGate& gate, EvalCounters& counters, std::vector<double>& best_cd,
              std::vector<int>& best_gt) {
  std::vector<GateLine> g_lines, p_lines;
  g_lines.reserve(g.size());
  p_lines.reserve(p.size());
  for (const PointSet& x : g) g_lines.emplace_back(x);
  for (const PointSet& x : p) p_lines.emplace_back(x);
  best_cd.assign(p.size(), std::numeric_limits<double>::infinity());
  best_gt.assign(p.size(), -1);
  for (size_t k = 0; k < p.size(); ++k) {
    for (size_t j = 0; j < g.size(); ++j) {
      ++counters.pairs;
      if (bbox_distance(p[k], g[j]) > t_max + kBoundSlack) continue;
      if (chamfer_lower_bound(p[k], g[j]) > t_max + kBoundSlack) continue;
      ++counters.pairs_exact;
      const double cd = chamfer_distance(p[k], g[j]);
      if (!(cd <= t_max) || !(cd < best_cd[k])) continue;
      ++counters.gate_calls;
      if (gate.intersects(p_lines[k], g_lines[j])) {
        best_cd[k] = cd;
        best_gt[k] = static_cast<int>(j);
      }
    }
  }
}

// Per threshold, greedy matching in descending score: a prediction is a TP
// when its best GT is within the threshold and not yet taken.
void mark_true_positives(const std::vector<double>& scores, const std::vector<double>& best_cd,
                         const std::vector<int>& best_gt, size_t num_gts,
                         const std::vector<double>& thresholds, std::vector<PredResult>& res) {
  const std::vector<int> order = order_by_score(scores);
  std::vector<char> taken(num_gts);
  for (size_t t = 0; t < thresholds.size(); ++t) {
    const double thr = thresholds[t];
    std::fill(taken.begin(), taken.end(), 0);
    for (int k : order) {
      const auto ku = static_cast<size_t>(k);
      if (best_gt[ku] >= 0 && best_cd[ku] <= thr) {
        char& tk = taken[static_cast<size_t>(best_gt[ku])];
        if (!tk) {
          tk = 1;
          res[ku].tp_bits |= (1u << t);
        }
      }
    }
  }
}

SampleResult evaluate_sample(const EvalSample& s, const EvalOptions& opt, BufferGate& gate) {
  const int num_classes = static_cast<int>(opt.class_names.size());
  const double t_max = *std::max_element(opt.thresholds.begin(), opt.thresholds.end());
  const int64_t geos_before = gate.stats().geos;
  SampleResult out;
  out.per_class.resize(static_cast<size_t>(num_classes));
  out.num_gts.assign(static_cast<size_t>(num_classes), 0);

  const std::vector<std::vector<PointSet>> gts = class_gts(s, opt, out.counters);
  std::vector<std::vector<PointSet>> preds;
  std::vector<std::vector<double>> scores;
  class_preds(s, opt, out.counters, preds, scores);

  std::vector<double> best_cd;
  std::vector<int> best_gt;
  for (size_t c = 0; c < static_cast<size_t>(num_classes); ++c) {
    const std::vector<PointSet>& g = gts[c];
    const std::vector<PointSet>& p = preds[c];
    out.num_gts[c] = static_cast<int64_t>(g.size());
    std::vector<PredResult>& res = out.per_class[c];
    res.resize(p.size());
    for (size_t k = 0; k < p.size(); ++k) res[k] = {scores[c][k], 0u};
    if (p.empty() || g.empty()) continue;
    best_gts(p, g, t_max, gate, out.counters, best_cd, best_gt);
    mark_true_positives(scores[c], best_cd, best_gt, g.size(), opt.thresholds, res);
  }
  out.counters.gate_geos = gate.stats().geos - geos_before;
  return out;
}

}  // namespace

void EvalOptions::validate() const {
  DTCL_CHECK(!class_names.empty(), ErrorKind::kConfig, "eval.classes", "needs at least one class");
  DTCL_CHECK(!thresholds.empty(), ErrorKind::kConfig, "eval.thresholds",
             "needs at least one threshold");
  DTCL_CHECK(thresholds.size() <= kMaxThresholds, ErrorKind::kConfig, "eval.thresholds", "at most ",
             kMaxThresholds, " thresholds, got ", thresholds.size());
  for (double t : thresholds) {
    // 100 is the distance MapTR gives to pairs failing the buffer gate.
    DTCL_CHECK(t > 0 && t < 100, ErrorKind::kConfig, "eval.thresholds",
               "thresholds must be in (0, 100) metres, got ", t);
  }
  DTCL_CHECK(num_sample_points >= 2, ErrorKind::kConfig, "eval.num_sample_points",
             "must be >= 2, got ", num_sample_points);
  DTCL_CHECK(gate_width > 0, ErrorKind::kConfig, "eval.gate_width", "must be > 0, got ",
             gate_width);
  DTCL_CHECK(num_threads >= 0, ErrorKind::kConfig, "eval.num_threads", "must be >= 0, got ",
             num_threads);
}

EvalResult evaluate(const std::vector<EvalSample>& samples, const EvalOptions& options) {
  options.validate();
  const Stopwatch since_start;
  const size_t num_classes = options.class_names.size();
  const size_t num_t = options.thresholds.size();

  std::vector<SampleResult> per_sample(samples.size());
  const int threads = static_cast<int>(std::max<size_t>(
      1, std::min(static_cast<size_t>(worker_threads(options.num_threads)), samples.size())));
  parallel_for_with_state(
      samples.size(), threads, [&] { return BufferGate(options.gate_width, options.gate_proof); },
      [&](BufferGate& gate, size_t i) {
        per_sample[i] = evaluate_sample(samples[i], options, gate);
      });

  EvalResult r;
  r.reset(options.class_names, options.thresholds);
  r.num_samples = static_cast<int64_t>(samples.size());
  r.num_threads = threads;
  for (const SampleResult& s : per_sample) {
    r.counters.pairs += s.counters.pairs;
    r.counters.pairs_exact += s.counters.pairs_exact;
    r.counters.gate_calls += s.counters.gate_calls;
    r.counters.gate_geos += s.counters.gate_geos;
    r.counters.dropped_preds += s.counters.dropped_preds;
    r.counters.ignored_labels += s.counters.ignored_labels;
  }

  for (size_t c = 0; c < num_classes; ++c) {
    std::vector<PredResult> all;
    int64_t num_gts = 0;
    for (const SampleResult& s : per_sample) {
      num_gts += s.num_gts[c];
      all.insert(all.end(), s.per_class[c].begin(), s.per_class[c].end());
    }
    r.num_gts[c] = num_gts;
    r.num_preds[c] = static_cast<int64_t>(all.size());
    // Sample order, then prediction order, for equal scores.
    std::stable_sort(all.begin(), all.end(),
                     [](const PredResult& a, const PredResult& b) { return a.score > b.score; });
    for (size_t t = 0; t < num_t; ++t) {
      // float32 cumulative sums, like numpy
      r.ap[c][t] = static_cast<double>(ranked_average_precision<float>(
          all.size(), num_gts, [&](size_t k) { return (all[k].tp_bits & (1u << t)) != 0; }));
    }
    // numpy: cls_aps[:, c].mean() over the thresholds (float64).
    r.ap_mean[c] = numpy_mean(r.ap[c].data(), num_t);
  }
  // numpy: cls_aps.mean(0).mean(); the mean over thresholds was taken per
  // class above (axis-0 means add rows in order, as numpy_mean does for < 8).
  r.map = numpy_mean(r.ap_mean.data(), num_classes);
  r.seconds = since_start.seconds();
  return r;
}

std::vector<double> threshold_preset(const std::string& name) {
  if (name == "maptr") return {0.5, 1.0, 1.5};
  if (name == "smn-100x50") return {1.0, 1.5, 2.0};
  DTCL_FAIL(ErrorKind::kUsage, "--preset", "unknown threshold preset '", name,
            "'; available: maptr, smn-100x50");
}

std::string format_table(const EvalResult& r) {
  return format_ap_rows(r, "AP@", "AP", {{"GT", &r.num_gts}, {"pred", &r.num_preds}}) +
         str_format("mAP %.4f  (%lld samples, %d threads, %.2f s)\n", r.map,
                    static_cast<long long>(r.num_samples), r.num_threads, r.seconds);
}

}  // namespace dtcl::eval
