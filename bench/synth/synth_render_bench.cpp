// Speed of the synthetic world: one camera image, one LiDAR sweep and the
// ground raster of a scene, per size preset; and a whole small dataset.
//
//   ninja -C build dtcl_bench_data && build/bin/dtcl_bench_data --benchmark_filter=Synth
#include <benchmark/benchmark.h>

#include <filesystem>

#include "synth/camera_rig.h"
#include "synth/ground_paint.h"
#include "synth/renderer.h"
#include "synth/road_network.h"
#include "synth/scene_plan.h"
#include "synth/synth_dataset.h"

namespace dtcl::synth {
namespace {

struct Fixture {
  World world = build_world(0, 4);
  ScenePlan scene = plan_scene(world, 0, 0, 10);
  Pose3 ego = scene.ego.pose(world, 0.0);
  GroundPaint paint{world, ego.translation.x() - 80, ego.translation.y() - 80,
                    ego.translation.x() + 80, ego.translation.y() + 80};
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_SynthCameraImage(benchmark::State& state) {
  const Fixture& f = fixture();
  const Rig rig = make_rig(static_cast<SizePreset>(state.range(0)));
  const auto boxes = boxes_at(f.world, f.scene, 0.0);
  const Pose3 cam2global = f.ego * rig.cameras[0].cam2ego;
  for (auto _ : state) {
    cv::Mat img = render_camera(f.paint, f.scene, rig.cameras[0], cam2global, boxes, 0, 0);
    benchmark::DoNotOptimize(img.data);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(size_name(static_cast<SizePreset>(state.range(0)))) + " images");
}
BENCHMARK(BM_SynthCameraImage)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_SynthLidarSweep(benchmark::State& state) {
  const Fixture& f = fixture();
  const Rig rig = make_rig(SizePreset::kTiny);
  const auto boxes = boxes_at(f.world, f.scene, 0.0);
  const Pose3 lidar2global = f.ego * rig.lidar2ego;
  for (auto _ : state) {
    auto pts = sample_lidar(f.paint, lidar2global, boxes, static_cast<int>(state.range(0)), 1);
    benchmark::DoNotOptimize(pts.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SynthLidarSweep)->Arg(360)->Arg(1080)->Unit(benchmark::kMillisecond);

void BM_SynthGroundRaster(benchmark::State& state) {
  const Fixture& f = fixture();
  const double x = f.ego.translation.x(), y = f.ego.translation.y();
  for (auto _ : state) {
    GroundPaint p(f.world, x - 100, y - 80, x + 100, y + 80);
    benchmark::DoNotOptimize(p.raster().data);
  }
}
BENCHMARK(BM_SynthGroundRaster)->Unit(benchmark::kMillisecond);

// The demo dataset: 16 scenes × 10 key frames, tiny, all cores.
void BM_SynthDemoDataset(benchmark::State& state) {
  const std::string out = (std::filesystem::temp_directory_path() / "dtcl_bench_synth").string();
  double ips = 0;
  for (auto _ : state) {
    SynthOptions o;
    o.out = out;
    o.scenes = static_cast<int>(state.range(0));
    o.frames = 10;
    const SynthStats st = generate_dataset(o);
    ips = st.images_per_second;
  }
  state.counters["images_per_s"] = ips;
  std::filesystem::remove_all(out);
}
BENCHMARK(BM_SynthDemoDataset)->Arg(16)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace dtcl::synth
BENCHMARK_MAIN();
