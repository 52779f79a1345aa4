// Speed of the Chamfer-AP evaluator on a nuScenes-val-sized input: 6019
// samples, ~20 GT and 50 predictions of 20 points each (deterministic,
// eval/synthetic_input.h). MapTR's own evaluator takes ~620 s for this on
// the project's 2-core machine.
//
//   ./build/bin/dtcl_bench_eval --benchmark_filter=NuscVal
#include <benchmark/benchmark.h>

#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "eval/chamfer.h"
#include "eval/chamfer_ap.h"
#include "eval/map_json.h"
#include "eval/synthetic_input.h"

namespace {

using namespace dtcl::eval;

const std::vector<EvalSample>& nusc_val_input() {
  static const std::vector<EvalSample> samples = make_synthetic_eval_input({});
  return samples;
}

// Evaluation of the in-memory input; arg = threads (0 = all cores).
void BM_EvalNuscVal(benchmark::State& state) {
  const auto& samples = nusc_val_input();
  EvalOptions opt;
  opt.num_threads = static_cast<int>(state.range(0));
  EvalResult r;
  for (auto _ : state) {
    r = evaluate(samples, opt);
    benchmark::DoNotOptimize(r.map);
  }
  state.counters["mAP"] = r.map;
  state.counters["samples"] = static_cast<double>(r.num_samples);
  state.counters["threads"] = r.num_threads;
  state.counters["exact_pairs"] = static_cast<double>(r.counters.pairs_exact);
  state.counters["geos_pairs"] = static_cast<double>(r.counters.gate_geos);
}
BENCHMARK(BM_EvalNuscVal)->Arg(1)->Arg(0)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// End to end, as `dtcl eval --results --gt` runs: read both JSON files,
// pair by token, evaluate with all cores.
void BM_EvalNuscValFromFiles(benchmark::State& state) {
  const auto& samples = nusc_val_input();
  EvalOptions opt;
  const std::string dir = "/tmp/dtcl_bench_eval_" + std::to_string(getpid());
  std::string cmd = "mkdir -p " + dir;
  if (std::system(cmd.c_str()) != 0) state.SkipWithError("cannot create temp dir");
  GtFile gt;
  ResultsFile res;
  for (const EvalSample& s : samples) {
    gt.tokens.push_back(s.token);
    gt.vectors.push_back(s.gts);
    res.tokens.push_back(s.token);
    res.vectors.push_back(s.preds);
  }
  write_gt_file(dir + "/gt.json", gt, opt.class_names);
  write_results_file(dir + "/results.json", res, opt.class_names);
  EvalResult r;
  for (auto _ : state) {
    auto paired = pair_by_token(read_gt_file(dir + "/gt.json", opt.class_names),
                                read_results_file(dir + "/results.json", opt.class_names));
    r = evaluate(paired, opt);
    benchmark::DoNotOptimize(r.map);
  }
  state.counters["mAP"] = r.map;
  std::remove((dir + "/gt.json").c_str());
  std::remove((dir + "/results.json").c_str());
  rmdir(dir.c_str());
}
BENCHMARK(BM_EvalNuscValFromFiles)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// One exact 100 x 100 Chamfer distance.
void BM_ChamferPair(benchmark::State& state) {
  dtcl::Polyline a, b;
  for (int i = 0; i < 7; ++i) {
    a.push_back({i * 1.5, 0.3 * i * i});
    b.push_back({i * 1.5 + 0.2, 0.3 * i * i - 0.1});
  }
  PointSet pa(dtcl::resample_by_arc_length(a, 100)), pb(dtcl::resample_by_arc_length(b, 100));
  for (auto _ : state) benchmark::DoNotOptimize(chamfer_distance(pa, pb));
}
BENCHMARK(BM_ChamferPair);

}  // namespace

BENCHMARK_MAIN();
