// The data benchmarks' Google Benchmark entry point.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
