// Loader throughput: samples/s of DataLoader at the nuScenes setting (6
// cameras 1600×900 JPEG → ×0.5 → 800×480, rasters on), 2 worker threads,
// batch 1; arg = history frames (0 or 1; 1 doubles the images per sample).
//
//   build-nusc/bin/dtcl_bench_data --benchmark_filter=Loader
#include <benchmark/benchmark.h>

#include <filesystem>

#include "../../tests/data/nuscenes_world_test_util.h"
#include "data/loader/data_loader.h"
#include "data/nuscenes/nuscenes_dataset.h"

namespace {

void BM_LoaderThroughput(benchmark::State& state) {
  const std::string root =
      std::filesystem::temp_directory_path().string() + "/dtcl_bench_loader_world";
  if (!std::filesystem::exists(root + "/splits.json")) {
    dtcl::test::NuscWorld w;
    w.frames = 12;
    w.width = 1600;
    w.height = 900;
    w.textured = true;
    w.write(root);
  }
  dtcl::data::DataConfig cfg;
  cfg.root = root;
  cfg.version = "v1.0-mini";
  cfg.splits_file = root + "/splits.json";
  cfg.history_frames = static_cast<int>(state.range(0));
  cfg.num_workers = 2;  // decoding threads of a batch
  auto ds = std::make_shared<dtcl::data::nusc::NuScenesDataset>(cfg, "train");
  dtcl::data::LoaderOptions o = dtcl::data::LoaderOptions::from_config(cfg, true);
  o.batch_size = 1;
  dtcl::data::DataLoader loader(ds, cfg, o);
  int64_t samples = 0, epoch = 0;
  dtcl::data::Batch b;
  for (auto _ : state) {
    if (!loader.next(b)) {
      loader.start_epoch(++epoch);
      loader.next(b);
    }
    samples += b.batch_size();
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LoaderThroughput)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);

}  // namespace
