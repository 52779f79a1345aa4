// Matching speed: the exact assignment solver alone and MapTR's full matcher
// (costs + solve) on the sizes training uses.
//   ninja -C build-losses dtcl_bench_losses && build-losses/bin/dtcl_bench_losses
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/assignment/linear_assignment.h"
#include "losses/map_matcher.h"

namespace {

std::vector<double> random_costs(int64_t rows, int64_t cols) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> uni(0.0, 10.0);
  std::vector<double> c(static_cast<size_t>(rows * cols));
  for (auto& x : c) x = uni(rng);
  return c;
}

// Args: rows (queries), cols (GT).
void BM_LinearAssignment(benchmark::State& state) {
  const int64_t rows = state.range(0), cols = state.range(1);
  const auto c = random_costs(rows, cols);
  for (auto _ : state) {
    auto a = dtcl::assignment::solve(c, rows, cols);
    benchmark::DoNotOptimize(a.total_cost);
  }
}
BENCHMARK(BM_LinearAssignment)->Args({50, 30})->Args({350, 180})->Unit(benchmark::kMicrosecond);

// The whole per-sample matcher: focal + 19-ordering point costs, then solve.
void BM_MapMatcher(benchmark::State& state) {
  const int64_t q = state.range(0), g = state.range(1);
  at::manual_seed(0);
  const auto logits = at::randn({q, 3});
  const auto pts = at::rand({q, 20, 2});
  dtcl::losses::NormalizedTargets gt;
  gt.labels = at::randint(0, 3, {g}, at::kLong);
  gt.points = at::rand({g, 19, 20, 2});
  gt.valid = at::ones({g, 19}, at::kBool);
  const dtcl::losses::MatcherOptions opt;
  for (auto _ : state) {
    auto m = dtcl::losses::match_instances(logits, pts, gt, opt);
    benchmark::DoNotOptimize(m.pred_idx.data_ptr());
  }
}
BENCHMARK(BM_MapMatcher)->Args({50, 30})->Args({350, 180})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
