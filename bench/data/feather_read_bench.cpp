// Feather reader speed on the real av2-api lidar sweeps (~1 MB, ~99k points,
// two LZ4-compressed record batches of linked blocks). Prints MB/s of file
// bytes and points/s:
//   build/bin/dtcl_bench_data --benchmark_filter=Feather
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "data/av2/feather_table.h"
#include "synth/feather_writer.h"

namespace {

std::string sweep_path() {
  const std::string rel =
      "/fixtures/av2-api/tests/unit/test_data/sensor/val/"
      "7fab2350-7eaf-3b7e-a39d-6937a4c1bede/sensors/lidar/315966265259836000.feather";
  // DTCL_SHARED_DIR, else ../shared beside the repository (found from this
  // file's path, which ccache may make relative, or from the working dir).
  std::vector<std::string> bases;
  if (const char* shared = std::getenv("DTCL_SHARED_DIR")) bases.push_back(shared);
  bases.push_back(
      (std::filesystem::path(__FILE__).parent_path().parent_path().parent_path().parent_path() /
       "shared")
          .string());
  for (const char* up : {"../shared", "../../shared", "../../../shared"}) bases.push_back(up);
  for (const std::string& b : bases) {
    if (std::filesystem::exists(b + rel)) return b + rel;
  }
  return bases.front() + rel;
}

std::vector<uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {});
}

// Decode only (file already in memory).
void BM_FeatherParseLidarSweep(benchmark::State& state) {
  const std::vector<uint8_t> bytes = slurp(sweep_path());
  if (bytes.empty()) {
    state.SkipWithError("fixture sweep not found (set DTCL_SHARED_DIR)");
    return;
  }
  int64_t rows = 0;
  for (auto _ : state) {
    auto t = dtcl::data::feather::parse_feather(bytes.data(), bytes.size(), "sweep");
    rows = t.num_rows();
    benchmark::DoNotOptimize(t);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(bytes.size()));
  state.counters["points/s"] =
      benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FeatherParseLidarSweep)->Unit(benchmark::kMillisecond);

// Read from disk, decode and widen x/y/z from float16 to float.
void BM_FeatherReadSweepXyz(benchmark::State& state) {
  const std::string path = sweep_path();
  const size_t size = slurp(path).size();
  if (size == 0) {
    state.SkipWithError("fixture sweep not found (set DTCL_SHARED_DIR)");
    return;
  }
  for (auto _ : state) {
    auto t = dtcl::data::feather::read_feather(path);
    auto x = t.column<float>("x");
    auto y = t.column<float>("y");
    auto z = t.column<float>("z");
    benchmark::DoNotOptimize(x.data());
    benchmark::DoNotOptimize(y.data());
    benchmark::DoNotOptimize(z.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(size));
}
BENCHMARK(BM_FeatherReadSweepXyz)->Unit(benchmark::kMillisecond);

// Writer: a 100k-point sweep, LZ4.
void BM_FeatherWriteSweepLz4(benchmark::State& state) {
  std::vector<float> v(100000);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(i % 977) * 0.0625f;
  dtcl::synth::FeatherWriter w;
  w.add_float16("x", v).add_float16("y", v).add_float16("z", v);
  int64_t out = 0;
  for (auto _ : state) {
    auto bytes = w.encode(dtcl::data::feather::Compression::kLz4Frame);
    out = static_cast<int64_t>(bytes.size());
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(v.size()) * 6);
  state.counters["file_bytes"] = static_cast<double>(out);
}
BENCHMARK(BM_FeatherWriteSweepLz4)->Unit(benchmark::kMillisecond);

}  // namespace
