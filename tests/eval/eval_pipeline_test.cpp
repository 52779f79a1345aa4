// Properties of the evaluator beyond the hand-computed cases: the linear
// resampler equals the shared one bit for bit, the buffer-gate proof agrees
// with GEOS, results do not depend on the thread count, and MapTR's JSON
// formats round-trip.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "eval/buffer_gate.h"
#include "eval/chamfer.h"
#include "eval/chamfer_ap.h"
#include "eval/map_json.h"
#include "eval/resample.h"
#include "eval/synthetic_input.h"
#include "test_paths.h"

namespace dtcl::eval {
namespace {

// A small fixed generator for test geometry.
struct Lcg {
  uint64_t s;
  double uniform(double lo, double hi) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * static_cast<double>(s >> 11) * 0x1.0p-53;
  }
};

Polyline random_line(Lcg& r, int n, double scale) {
  Polyline p;
  double x = r.uniform(-5, 5), y = r.uniform(-5, 5);
  for (int i = 0; i < n; ++i) {
    p.push_back({x, y});
    x += r.uniform(-scale, scale);
    y += r.uniform(-scale, scale);
  }
  return p;
}

TEST(ResampleLinear, BitIdenticalToSharedResampler) {
  Lcg r{7};
  for (int t = 0; t < 300; ++t) {
    Polyline line = random_line(r, 2 + t % 40, t % 3 == 0 ? 0.01 : 3.0);
    if (t % 10 == 0) line.push_back(line.front());            // closed ring
    if (t % 17 == 0) line.insert(line.begin() + 1, line[1]);  // repeated vertex
    for (int n : {2, 20, 100}) {
      const Polyline a = resample_linear(line, n);
      const Polyline b = resample_by_arc_length(line, n);
      ASSERT_EQ(a.size(), b.size());
      for (size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i], b[i]) << "line " << t << " n " << n << " point " << i;
      }
    }
  }
  const Polyline flat = resample_linear({{1, 2}, {1, 2}, {1, 2}}, 5);
  EXPECT_EQ(flat, Polyline(5, Point2{1, 2}));
}

TEST(BufferGate, ProofAgreesWithGeos) {
  Lcg r{11};
  BufferGate with_proof(2.0, true), geos_only(2.0, false);
  int positives = 0;
  for (int t = 0; t < 400; ++t) {
    // Near copies (the pairs the evaluator sends), zig-zags and far pairs.
    const double scale = t % 4 == 0 ? 0.8 : 3.0;
    Polyline a = random_line(r, 2 + t % 20, scale);
    Polyline b = a;
    const double off = r.uniform(0.0, 4.5);
    const double ang = r.uniform(0.0, 6.28318);
    for (Point2& p : b) {
      p.x += off * std::cos(ang) + r.uniform(-0.3, 0.3);
      p.y += off * std::sin(ang) + r.uniform(-0.3, 0.3);
    }
    if (t % 5 == 0) std::reverse(b.begin(), b.end());
    if (t % 7 == 0) b.resize(2);
    PointSet pa(resample_linear(a, 100)), pb(resample_linear(b, 100));
    GateLine la(pa), lb(pb), la2(pa), lb2(pb);
    const bool fast = with_proof.intersects(la, lb);
    const bool exact = geos_only.intersects(la2, lb2);
    ASSERT_EQ(fast, exact) << "pair " << t;
    positives += exact;
  }
  EXPECT_GT(positives, 100);
  EXPECT_GT(with_proof.stats().proved, 100);
  EXPECT_EQ(geos_only.stats().proved, 0);
}

TEST(BufferGate, GeosCases) {
  BufferGate gate(2.0, false);
  auto test = [&](const Polyline& a, const Polyline& b) {
    PointSet pa(resample_linear(a, 100)), pb(resample_linear(b, 100));
    GateLine la(pa), lb(pb);
    return gate.intersects(la, lb);
  };
  // Flat caps: end to end with a gap never touch; side by side 3.9 m apart do.
  EXPECT_FALSE(test({{0, 0}, {1, 0}}, {{1.2, 0}, {2.2, 0}}));
  EXPECT_TRUE(test({{0, 0}, {1, 0}}, {{0, 3.9}, {1, 3.9}}));
  EXPECT_FALSE(test({{0, 0}, {1, 0}}, {{0, 4.1}, {1, 4.1}}));
  // Zero-length lines have empty buffers.
  EXPECT_FALSE(test({{0, 0}, {0, 0}}, {{0, 0}, {0, 0}}));
  // A mitre spike of a sharp corner (11 degrees, kept by the resampling at
  // sample 33 of 99) reaches far beyond 2 m: a round join would stop at x=12.
  EXPECT_TRUE(test({{0, 0}, {10, 1}, {-10, 3}}, {{14, 1.5}, {15, 1.5}}));
  EXPECT_FALSE(test({{0, 0}, {10, 1}, {-10, 3}}, {{22, 1.5}, {23, 1.5}}));
}

EvalResult eval_threads(const std::vector<EvalSample>& s, int threads) {
  EvalOptions opt;
  opt.num_threads = threads;
  return evaluate(s, opt);
}

TEST(ChamferAp, SameNumbersForAnyThreadCount) {
  const auto samples = make_synthetic_eval_input({.num_samples = 60, .seed = 3});
  const EvalResult one = eval_threads(samples, 1);
  EXPECT_GT(one.map, 0.05);
  EXPECT_LT(one.map, 0.95);
  for (int threads : {2, 3, 8}) {
    const EvalResult many = eval_threads(samples, threads);
    EXPECT_EQ(many.ap, one.ap) << threads;
    EXPECT_EQ(many.map, one.map) << threads;
    EXPECT_EQ(many.num_gts, one.num_gts);
    EXPECT_EQ(many.num_preds, one.num_preds);
  }
  // The proof-free gate gives the same numbers.
  EvalOptions geos;
  geos.gate_proof = false;
  EXPECT_EQ(evaluate(samples, geos).ap, one.ap);
}

TEST(ChamferAp, SyntheticInputIsDeterministic) {
  const auto a = make_synthetic_eval_input({.num_samples = 5, .seed = 9});
  const auto b = make_synthetic_eval_input({.num_samples = 5, .seed = 9});
  ASSERT_EQ(a.size(), 5u);
  for (size_t s = 0; s < a.size(); ++s) {
    ASSERT_EQ(a[s].preds.size(), 50u);
    ASSERT_EQ(a[s].gts.size(), b[s].gts.size());
    for (size_t k = 0; k < a[s].preds.size(); ++k) {
      EXPECT_EQ(a[s].preds[k].points, b[s].preds[k].points);
      EXPECT_EQ(a[s].preds[k].score, b[s].preds[k].score);
    }
  }
}

TEST(MapJson, RoundTripsGtAndResults) {
  const std::string dir = test::make_temp_dir("eval_json");
  const std::vector<std::string> classes = {"divider", "ped_crossing", "boundary"};
  const auto samples = make_synthetic_eval_input({.num_samples = 4, .seed = 1});
  GtFile gt;
  ResultsFile res;
  res.meta = make_results_meta("cfg123", "cache456", "ckpt/epoch_24.pt");
  for (auto it = samples.rbegin(); it != samples.rend(); ++it) {  // results in another order
    res.tokens.push_back(it->token);
    res.vectors.push_back(it->preds);
  }
  for (const EvalSample& s : samples) {
    gt.tokens.push_back(s.token);
    gt.vectors.push_back(s.gts);
  }
  write_gt_file(dir + "/gt.json", gt, classes);
  write_results_file(dir + "/res.json", res, classes);
  const GtFile gt2 = read_gt_file(dir + "/gt.json", classes);
  const ResultsFile res2 = read_results_file(dir + "/res.json", classes);
  EXPECT_EQ(res2.meta.at("config_hash"), "cfg123");
  EXPECT_EQ(res2.meta.at("checkpoint"), "ckpt/epoch_24.pt");
  EXPECT_EQ(res2.meta.at("use_camera"), true);
  const auto paired = pair_by_token(gt2, res2);
  ASSERT_EQ(paired.size(), samples.size());
  for (size_t s = 0; s < samples.size(); ++s) {
    EXPECT_EQ(paired[s].token, samples[s].token);
    ASSERT_EQ(paired[s].gts.size(), samples[s].gts.size());
    for (size_t k = 0; k < paired[s].gts.size(); ++k) {
      EXPECT_EQ(paired[s].gts[k].points, samples[s].gts[k].points);  // exact doubles
      EXPECT_EQ(paired[s].gts[k].label, samples[s].gts[k].label);
    }
    ASSERT_EQ(paired[s].preds.size(), samples[s].preds.size());
    for (size_t k = 0; k < paired[s].preds.size(); ++k) {
      EXPECT_EQ(paired[s].preds[k].points, samples[s].preds[k].points);
      EXPECT_EQ(paired[s].preds[k].score, samples[s].preds[k].score);
    }
  }
  EvalOptions opt;
  EXPECT_EQ(evaluate(paired, opt).ap, evaluate(samples, opt).ap);
}

TEST(MapJson, ReadsMaptrStyleFilesByTypeOrName) {
  const std::string dir = test::make_temp_dir("eval_json_maptr");
  std::ofstream(dir + "/gt.json") << R"({"GTs": [{"sample_token": "a", "vectors": [
      {"pts": [[0, 0], [10, 0]], "pts_num": 2, "cls_name": "divider", "type": 0},
      {"pts": [[0, 5], [10, 5]], "pts_num": 2, "cls_name": "centerline", "type": 3}]}]})";
  std::ofstream(dir + "/res.json") << R"({"meta": {"use_camera": true}, "results": {
      "a": {"vectors": [{"pts": [[0, 0.25], [10, 0.25]], "pts_num": 2, "cls_name": "divider",
                         "confidence_level": 0.5}]}}})";
  const std::vector<std::string> classes = {"divider", "ped_crossing", "boundary"};
  auto samples = pair_by_token(read_gt_file(dir + "/gt.json", classes),
                               read_results_file(dir + "/res.json", classes));
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].gts[1].label, -1);  // class 3 is not evaluated
  EXPECT_EQ(samples[0].preds[0].label, 0);
  EvalResult r = evaluate(samples, EvalOptions{});
  EXPECT_EQ(r.ap[0], (std::vector<double>{1.0, 1.0, 1.0}));
  EXPECT_EQ(r.counters.ignored_labels, 1);
  nlohmann::json m = metrics_to_json(r, EvalOptions{});
  EXPECT_EQ(m["AP"]["divider"]["0.5"], 1.0);
  EXPECT_EQ(m["AP_mean"]["boundary"], 0.0);
  EXPECT_EQ(m["mAP"], 1.0 / 3.0);
}

TEST(MapJson, TokenMismatchListsCounts) {
  GtFile gt;
  gt.tokens = {"a", "b", "c"};
  gt.vectors.resize(3);
  ResultsFile res;
  res.tokens = {"a", "x"};
  res.vectors.resize(2);
  DTCL_EXPECT_THROW_WITH(pair_by_token(gt, res),
                         "results: the results do not cover the GT samples: 2 GT sample(s) "
                         "missing from the results, 1 result sample(s) not in the GT; first "
                         "missing: b; first extra: x");
  res.tokens = {"a", "a"};
  DTCL_EXPECT_THROW_WITH(pair_by_token(gt, res), "results: sample token a appears twice");
}

TEST(MapJson, BadFilesAreNamed) {
  const std::string dir = test::make_temp_dir("eval_json_bad");
  std::ofstream(dir + "/x.json") << R"({"results": []})";
  DTCL_EXPECT_THROW_WITH(read_gt_file(dir + "/x.json", {"divider"}),
                         dir + "/x.json: no \"GTs\" key (not a MapTR GT file)");
  std::ofstream(dir + "/y.json")
      << R"({"GTs": [{"sample_token": "t", "vectors": [{"pts": [[1]]}]}]})";
  DTCL_EXPECT_THROW_WITH(read_gt_file(dir + "/y.json", {"divider"}),
                         dir +
                             "/y.json: sample t vector 0 has neither an integer \"type\" nor "
                             "a \"cls_name\"");
  DTCL_EXPECT_THROW_WITH(read_gt_file(dir + "/missing.json", {"divider"}),
                         dir + "/missing.json: cannot read the file");
}

}  // namespace
}  // namespace dtcl::eval
