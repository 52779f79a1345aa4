// Google Benchmark of the ops layer: every kernel workload of
// ops/kernel_bench.h (real-config shapes, forward + backward), fast and
// reference. Run: DTCL_THREADS=2 build-*/bin/dtcl_bench_ops --benchmark_filter=decoder
#include <benchmark/benchmark.h>

#include <ATen/Parallel.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "kernels/kernel_bench.h"

namespace {

void bench_kernel(benchmark::State& state, const std::string& name, dtcl::ops::KernelImpl impl) {
  const dtcl::ops::KernelWorkload k(name);
  k.run(impl);  // warm-up (allocations, thread pool)
  for (auto _ : state) {
    benchmark::DoNotOptimize(k.run(impl));
  }
  state.SetLabel(k.shape() + ", threads=" + std::to_string(at::get_num_threads()));
}

int register_all() {
  // Same knob as the test main: DTCL_THREADS sets the intra-op threads.
  if (const char* t = std::getenv("DTCL_THREADS")) at::set_num_threads(std::atoi(t));
  for (const std::string& name : dtcl::ops::kernel_benchmark_names()) {
    for (auto impl : {dtcl::ops::KernelImpl::kFast, dtcl::ops::KernelImpl::kReference}) {
      benchmark::RegisterBenchmark(
          (name + "/" + dtcl::ops::to_string(impl)).c_str(),
          [name, impl](benchmark::State& s) { bench_kernel(s, name, impl); })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(3);
    }
  }
  return 0;
}

const int registered = register_all();

}  // namespace

BENCHMARK_MAIN();
