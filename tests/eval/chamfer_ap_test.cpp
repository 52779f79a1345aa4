// Hand-computed cases of MapTR's Chamfer-AP protocol (../shared/spec/eval.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "eval/chamfer.h"
#include "eval/chamfer_ap.h"
#include "eval/numpy_sum.h"
#include "test_paths.h"

namespace dtcl::eval {
namespace {

constexpr int kDivider = 0, kPed = 1, kBoundary = 2;

Polyline hline(double x0, double x1, double y) { return {{x0, y}, {x1, y}}; }

EvalSample sample(std::vector<MapInstance> gts, std::vector<ScoredInstance> preds) {
  EvalSample s;
  s.token = "s";
  s.gts = std::move(gts);
  s.preds = std::move(preds);
  return s;
}

EvalResult run(std::vector<EvalSample> samples, EvalOptions opt = {}) {
  opt.num_threads = 1;
  return evaluate(samples, opt);
}

TEST(NumpySum, MatchesNumpyGoldenValues) {
  // Golden values from numpy 1.24 (np.mean / np.sum of the same arrays).
  std::vector<double> a, b;
  for (int i = 0; i < 100; ++i) a.push_back(i * 0.1);
  for (int i = 0; i < 100; ++i) b.push_back(1.0 / (i + 1));
  EXPECT_EQ(numpy_mean(a.data(), a.size()), 4.95);
  EXPECT_EQ(numpy_mean(b.data(), b.size()), 0.05187377517639621);
  std::vector<float> c;
  for (int i = 0; i < 1000; ++i) c.push_back(static_cast<float>((i % 7) * 0.3 + 1e-3 * i));
  // A left-to-right float32 sum gives 1398.60009765625 here.
  EXPECT_EQ(numpy_sum(c.data(), c.size()), 1398.5999755859375f);
  std::vector<double> d;
  for (int i = 0; i < 5; ++i) d.push_back(1.0 / (i + 3));
  EXPECT_EQ(numpy_sum(d.data(), d.size()), 1.0928571428571427);
}

TEST(Chamfer, ParallelLinesGiveTheirOffset) {
  PointSet g(resample_by_arc_length(hline(0, 10, 0), 100));
  PointSet p(resample_by_arc_length(hline(0, 10, 0.5), 100));
  EXPECT_EQ(chamfer_distance(p, g), 0.5);
  EXPECT_LE(chamfer_lower_bound(p, g), 0.5);
  EXPECT_LE(bbox_distance(p, g), chamfer_lower_bound(p, g));
}

TEST(Chamfer, EndToEndPiecesAreSevenTenthsApart) {
  PointSet g(resample_by_arc_length(hline(0, 1, 0), 100));
  PointSet p(resample_by_arc_length(hline(1.2, 2.2, 0), 100));
  EXPECT_NEAR(chamfer_distance(p, g), 0.7, 1e-12);
}

TEST(Chamfer, BlindToDirectionAndSymmetric) {
  Polyline line = {{0, 0}, {3, 1}, {5, 4}, {9, 4.5}};
  Polyline gt = {{0.2, 0.3}, {4, 2}, {9.5, 5}};
  Polyline rev(line.rbegin(), line.rend());
  PointSet p(resample_by_arc_length(line, 100)), r(resample_by_arc_length(rev, 100)),
      g(resample_by_arc_length(gt, 100));
  EXPECT_NEAR(chamfer_distance(p, g), chamfer_distance(r, g), 1e-12);
  EXPECT_EQ(chamfer_distance(p, g), chamfer_distance(g, p));
  EXPECT_LE(chamfer_lower_bound(p, g), chamfer_distance(p, g));
}

TEST(AveragePrecision, HandComputedVocArea) {
  // mpre from the right: [1, 1, 2/3, 2/3, 0]; recall steps 0->0.5 and 0.5->1.
  const float third = 2.0f / 3.0f;
  const float ap = average_precision_area({0.5f, 0.5f, 1.0f}, {1.0f, 0.5f, third});
  EXPECT_EQ(ap, 0.5f * 1.0f + 0.5f * third);
  EXPECT_EQ(average_precision_area({}, {}), 0.0f);
  EXPECT_EQ(average_precision_area({0.0f, 0.0f}, {0.0f, 0.0f}), 0.0f);
}

TEST(ChamferAp, PerfectPredictionGivesOne) {
  EvalResult r = run({sample({{kDivider, {{0, 0}, {4, 1}, {10, 1}}}},
                             {{kDivider, 0.9, {{0, 0}, {4, 1}, {10, 1}}}})});
  for (double ap : r.ap[kDivider]) EXPECT_EQ(ap, 1.0);
  EXPECT_EQ(r.ap_mean[kDivider], 1.0);
  // ped_crossing and boundary have no GT: AP 0, still counted in the mAP.
  EXPECT_EQ(r.ap_mean[kPed], 0.0);
  EXPECT_EQ(r.ap_mean[kBoundary], 0.0);
  EXPECT_EQ(r.map, 1.0 / 3.0);
  EXPECT_EQ(r.num_gts[kDivider], 1);
  EXPECT_EQ(r.num_preds[kDivider], 1);
}

TEST(ChamferAp, ReversedPolylineStillMatches) {
  EvalResult r = run({sample({{kBoundary, {{0, 0}, {4, 1}, {10, 1}}}},
                             {{kBoundary, 0.9, {{10, 1}, {4, 1}, {0, 0}}}})});
  for (double ap : r.ap[kBoundary]) EXPECT_EQ(ap, 1.0);
}

TEST(ChamferAp, ThresholdsAreInclusive) {
  // A line offset by d has CD exactly d. Just inside each threshold: TP from
  // that threshold up; just outside: FP there.
  const std::vector<double> t = {0.5, 1.0, 1.5};
  for (size_t k = 0; k < t.size(); ++k) {
    for (double d : {t[k], std::nextafter(t[k], 2.0) + 1e-9}) {
      EvalResult r =
          run({sample({{kDivider, hline(0, 10, 0)}}, {{kDivider, 0.9, hline(0, 10, d)}})});
      for (size_t j = 0; j < t.size(); ++j) {
        const bool tp = d <= t[j];
        EXPECT_EQ(r.ap[kDivider][j], tp ? 1.0 : 0.0) << "offset " << d << " threshold " << t[j];
      }
    }
  }
}

TEST(ChamferAp, SecondPredictionOnOneGtIsFalsePositive) {
  // GT A at y=0 and a far GT C nobody detects. The higher-scored prediction
  // (CD 0.3) takes A; the better but lower-scored one (CD 0) is an FP:
  // recall [1/2, 1/2], precision [1, 1/2] -> AP 0.5 (0.25 if matched by CD).
  EvalResult r =
      run({sample({{kDivider, hline(0, 10, 0)}, {kDivider, hline(0, 10, 20)}},
                  {{kDivider, 0.9, hline(0, 10, 0.3)}, {kDivider, 0.8, hline(0, 10, 0.0)}})});
  for (double ap : r.ap[kDivider]) EXPECT_EQ(ap, 0.5);
}

TEST(ChamferAp, NoFallbackToTheSecondNearestGt) {
  // GTs A (y=0) and B (y=1.2). p2 (y=0.5) is nearest to A (CD 0.5), which p1
  // took; B (CD 0.7) is free but p2 does not fall back: FP at every
  // threshold. recall [1/2, 1/2], precision [1, 1/2] -> AP 0.5 (1 with fallback).
  EvalResult r =
      run({sample({{kDivider, hline(0, 10, 0)}, {kDivider, hline(0, 10, 1.2)}},
                  {{kDivider, 0.9, hline(0, 10, 0)}, {kDivider, 0.8, hline(0, 10, 0.5)}})});
  for (double ap : r.ap[kDivider]) EXPECT_EQ(ap, 0.5);
}

TEST(ChamferAp, ZeroLengthLineNeverMatches) {
  // A point-like prediction on the GT has CD ~1.27 (< 1.5) but an empty buffer.
  PointSet g(resample_by_arc_length(hline(0, 10, 0), 100));
  PointSet p(resample_by_arc_length({{5, 0}, {5, 0}}, 100));
  ASSERT_LT(chamfer_distance(p, g), 1.5);
  EvalResult r = run({sample({{kDivider, hline(0, 10, 0)}}, {{kDivider, 0.9, {{5, 0}, {5, 0}}}})});
  for (double ap : r.ap[kDivider]) EXPECT_EQ(ap, 0.0);
  // Not even an identical zero-length GT (CD 0).
  EvalResult same = run({sample({{kPed, {{3, 3}, {3, 3}}}}, {{kPed, 0.9, {{3, 3}, {3, 3}}}})});
  for (double ap : same.ap[kPed]) EXPECT_EQ(ap, 0.0);
}

TEST(ChamferAp, EndToEndShortPiecesNeverMatch) {
  // CD 0.7, but flat caps do not reach across the 0.2 m gap.
  EvalResult r = run({sample({{kDivider, hline(0, 1, 0)}}, {{kDivider, 0.9, hline(1.2, 2.2, 0)}})});
  for (double ap : r.ap[kDivider]) EXPECT_EQ(ap, 0.0);
  // Side by side at the same CD they do: FP at 0.5, TP at 1.0 and 1.5.
  EvalResult side =
      run({sample({{kDivider, hline(0, 1, 0)}}, {{kDivider, 0.9, hline(0, 1, 0.7)}})});
  EXPECT_EQ(side.ap[kDivider], (std::vector<double>{0.0, 1.0, 1.0}));
}

TEST(ChamferAp, ClassWithoutGtScoresZeroAndCountsInMap) {
  EvalResult r = run({sample({{kDivider, hline(0, 10, 0)}, {kBoundary, hline(0, 10, 5)}},
                             {{kDivider, 0.9, hline(0, 10, 0)},
                              {kBoundary, 0.8, hline(0, 10, 5)},
                              {kPed, 0.95, {{0, 0}, {1, 0}, {1, 1}, {0, 0}}}})});
  EXPECT_EQ(r.num_gts[kPed], 0);
  EXPECT_EQ(r.num_preds[kPed], 1);
  EXPECT_EQ(r.ap_mean[kPed], 0.0);
  EXPECT_EQ(r.map, 2.0 / 3.0);
}

TEST(ChamferAp, ScoreTiesKeepInputOrder) {
  // p1 (CD 0.7) and p2 (CD 0) tie at 0.5 and come in that order. At 0.5 m:
  // [FP, TP] -> recall [0, 1/2], precision [0, 1/2] -> AP 0.25. At 1.0 m p1
  // takes A and p2 is an FP: [TP, FP] -> AP 0.5.
  std::vector<ScoredInstance> preds = {{kDivider, 0.5, hline(0, 10, 0.7)},
                                       {kDivider, 0.5, hline(0, 10, 0.0)}};
  std::vector<MapInstance> gts = {{kDivider, hline(0, 10, 0)}, {kDivider, hline(0, 10, 20)}};
  EvalResult r = run({sample(gts, preds)});
  EXPECT_EQ(r.ap[kDivider][0], 0.25);
  EXPECT_EQ(r.ap[kDivider][1], 0.5);
  // The same tie across two samples: sample order decides.
  EvalSample s1 = sample({{kDivider, hline(0, 10, 0)}}, {{kDivider, 0.5, hline(0, 10, 0.7)}});
  EvalSample s2 = sample({{kDivider, hline(0, 10, 0)}}, {{kDivider, 0.5, hline(0, 10, 0.0)}});
  s2.token = "s2";
  // At 0.5: [FP, TP], num_gts 2 -> recall [0, 1/2], precision [0, 1/2] -> 0.25.
  EXPECT_EQ(run({s1, s2}).ap[kDivider][0], 0.25);
  // Swapped: [TP, FP] -> recall [1/2, 1/2], precision [1, 1/2] -> 0.5.
  EXPECT_EQ(run({s2, s1}).ap[kDivider][0], 0.5);
}

TEST(ChamferAp, PredictionsWithFewerThanTwoPointsAreDropped) {
  EvalResult r = run({sample({{kDivider, hline(0, 10, 0)}},
                             {{kDivider, 0.99, {{1, 1}}}, {kDivider, 0.9, hline(0, 10, 0)}})});
  EXPECT_EQ(r.num_preds[kDivider], 1);
  EXPECT_EQ(r.counters.dropped_preds, 1);
  for (double ap : r.ap[kDivider]) EXPECT_EQ(ap, 1.0);
}

TEST(ChamferAp, PresampledPredictionsKeptWithMaptrv2Flag) {
  // A 100-point prediction along the GT, crowded into its first metre: used
  // as given, most GT points are metres from it (CD > 1.5).
  Polyline gt = hline(0, 10, 0);
  Polyline uneven;
  for (int i = 0; i < 99; ++i) uneven.push_back({i / 98.0, 0.0});  // 99 points in [0, 1]
  uneven.push_back({10.0, 0.0});
  EvalOptions v2;
  v2.keep_presampled_predictions = true;
  EvalResult main_r = run({sample({{kDivider, gt}}, {{kDivider, 0.9, uneven}})});
  EvalResult v2_r = run({sample({{kDivider, gt}}, {{kDivider, 0.9, uneven}})}, v2);
  EXPECT_EQ(main_r.ap[kDivider][0], 1.0);
  EXPECT_EQ(v2_r.ap[kDivider][0], 0.0);
}

TEST(ChamferAp, BadInputsAreNamed) {
  DTCL_EXPECT_THROW_WITH(run({sample({{kDivider, {{0, 0}}}}, {})}),
                         "s: a GT instance of class divider has 1 point(s); GT "
                         "lines need at least 2");
  EvalOptions bad;
  bad.thresholds = {0.5, 100.0};
  DTCL_EXPECT_THROW_WITH(run({}, bad),
                         "eval.thresholds: thresholds must be in (0, 100) metres, "
                         "got 100");
  DTCL_EXPECT_THROW_WITH(threshold_preset("nusc"),
                         "--preset: unknown threshold preset 'nusc'; available: "
                         "maptr, smn-100x50");
  EXPECT_EQ(threshold_preset("smn-100x50"), (std::vector<double>{1.0, 1.5, 2.0}));
  EXPECT_EQ(threshold_key(1.0), "1.0");
  EXPECT_EQ(threshold_key(0.5), "0.5");
}

}  // namespace
}  // namespace dtcl::eval
