// Speed of C-mAP (MapTracker's protocol, eval/consistency/cmap.h) on a
// nuScenes-val-sized sequence input: 150 scenes, 6019 frames, the ego
// driving 2.5 m per frame (nuScenes: 2 Hz at ~5 m/s) through a static map
// built from eval/synthetic_input.h (~20 GT, 50 predictions per frame, of
// which those above 0.4 are linked into tracks). MapTracker's Python
// scripts take minutes for this with 10-16 worker processes.
//
//   ./build/bin/dtcl_bench_eval --benchmark_filter=Cmap
#include <benchmark/benchmark.h>

#include <cmath>

#include "eval/consistency/cmap.h"
#include "eval/consistency/cmap_input.h"
#include "eval/synthetic_input.h"

namespace {

using namespace dtcl;
using namespace dtcl::eval;

constexpr int kScenes = 150, kFrames = 6019;
constexpr double kStep = 2.5;  // metres per frame along the model frame's +y

// Keeps the vertices inside the 30 x 60 m patch (a crude clip: enough for
// timing, the protocol does not assume clipped input).
Polyline inside(const Polyline& l) {
  Polyline out;
  for (const Point2& p : l)
    if (std::fabs(p.x) <= 15.0 && std::fabs(p.y) <= 30.0) out.push_back(p);
  return out;
}

const std::vector<CmapSample>& nusc_val_sequences() {
  static const std::vector<CmapSample> samples = [] {
    SyntheticEvalSpec spec;
    spec.num_samples = kScenes;
    const std::vector<EvalSample> maps = make_synthetic_eval_input(spec);
    std::vector<CmapSample> out;
    out.reserve(kFrames);
    for (int s = 0; s < kScenes; ++s) {
      const int frames = kFrames / kScenes + (s < kFrames % kScenes ? 1 : 0);
      for (int f = 0; f < frames; ++f) {
        // The map is fixed in the scene's global frame; the ego drives
        // kStep per frame along +y and jumps back 20 m every 8 frames
        // (so the patch keeps seeing the synthetic map).
        const double d = std::fmod(kStep * f, 20.0);
        CmapSample c;
        c.token = "s" + std::to_string(s) + "_" + std::to_string(f);
        c.frame.scene = "scene-" + std::to_string(1000 + s);
        c.frame.pose.translation = {0.0, d, 0.0};
        auto shift = [&](Polyline l) {
          for (Point2& p : l) p.y -= d;
          return inside(l);
        };
        for (const MapInstance& g : maps[static_cast<size_t>(s)].gts) {
          Polyline l = shift(g.points);
          if (l.size() >= 2) c.gts.push_back({g.label, std::move(l)});
        }
        for (const ScoredInstance& p : maps[static_cast<size_t>(s)].preds) {
          Polyline l = shift(p.points);
          if (l.size() >= 2) c.preds.push_back({p.label, p.score, std::move(l)});
        }
        out.push_back(std::move(c));
      }
    }
    return out;
  }();
  return samples;
}

// arg 0: threads (0 = all cores); arg 1: 1 = identities given (skips the
// prediction tracks).
void BM_CmapNuscVal(benchmark::State& state) {
  std::vector<CmapSample> samples = nusc_val_sequences();
  if (state.range(1) == 1) {
    for (CmapSample& s : samples) {
      s.pred_track_ids.resize(s.preds.size());
      for (size_t k = 0; k < s.preds.size(); ++k) s.pred_track_ids[k] = static_cast<int64_t>(k);
    }
  }
  CmapOptions opt;
  opt.num_threads = static_cast<int>(state.range(0));
  opt.grid = cmap_layout({-15, -30, 15, 30}, samples);
  CmapResult r;
  for (auto _ : state) {
    r = evaluate_cmap(samples, opt);
    benchmark::DoNotOptimize(r.cmap);
  }
  state.counters["C-mAP"] = r.cmap;
  state.counters["cmap_s"] = r.seconds;
  state.counters["frames"] = static_cast<double>(r.num_samples);
  state.counters["scenes"] = static_cast<double>(r.num_scenes);
  state.counters["threads"] = r.num_threads;
  int64_t preds = 0, tracks = 0;
  for (size_t c = 0; c < r.num_preds.size(); ++c) {
    preds += r.num_preds[c];
    tracks += r.num_pred_tracks[c];
  }
  state.counters["preds"] = static_cast<double>(preds);
  state.counters["pred_tracks"] = static_cast<double>(tracks);
}
BENCHMARK(BM_CmapNuscVal)
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
