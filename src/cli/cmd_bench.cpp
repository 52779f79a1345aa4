// dtcl bench: model-only latency / FPS of a config on random inputs (random
// or checkpoint weights), or the custom kernels against their references.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/device.h"
#include "core/error.h"
#include "models/dtcl_mapper.h"
#include "models/synthetic_frame.h"
#include "ops/kernel_bench.h"
#include "train/experiment_config.h"

namespace dtcl::cli {
namespace {

data::FrameBatch to_device(data::FrameBatch f, const c10::Device& d) {
  for (auto* t : {&f.images, &f.model2img, &f.intrinsics, &f.cam2model, &f.img_aug, &f.can_bus}) {
    *t = t->to(d);
  }
  return f;
}

}  // namespace

int run_bench(const Args& args) {
  ArgParser p("bench", "Latency and FPS of a config (model only), or of the custom kernels.");
  p.positional("CONFIG", "config file", false);
  p.positional("CKPT", "model weights saved with torch::save (random weights if omitted)", false);
  p.flag("--kernels", "benchmark each custom kernel against its reference");
  p.flag("--params-only", "build the model, print its parameter counts and stop (no forward)");
  p.option("--iters", "N", "timed iterations", "10");
  p.option("--warmup", "N", "warm-up iterations", "2");
  p.option("--batch", "N", "samples per forward", "1");
  p.option("--device", "cpu|cuda:N", "device", "cpu");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  const int iters = p.get_int("--iters"), warmup = p.get_int("--warmup");
  if (p.has("--kernels")) {
    ops::run_kernel_benchmarks(std::cout, iters);
    return 0;
  }
  DTCL_CHECK(iters >= 1, ErrorKind::kConfig, "--iters", "must be >= 1, got ", iters);
  DTCL_CHECK(p.num_pos() >= 1, ErrorKind::kConfig, "bench", "expected CONFIG (or --kernels)");
  const auto rc = train::load_experiment(p.pos(0), p.all("--set"));
  const auto& cfg = rc.config;
  const auto device = parse_device(p.get("--device"));
  auto model = models::build_model(cfg.model, cfg.data);
  if (p.num_pos() >= 2) torch::load(model, p.pos(1));
  model->to(device);
  model->eval();
  const auto [params, trainable] = models::count_parameters(*model);
  if (p.has("--params-only")) {
    std::cout << cfg.name << ": parameters " << params << " (" << trainable << " trainable)\n";
    return 0;
  }
  const int64_t cams = cfg.data.cameras.empty()
                           ? (cfg.data.dataset == data::DatasetKind::kArgoverse2 ? 7 : 6)
                           : static_cast<int64_t>(cfg.data.cameras.size());
  // The padded network input of the reference pipeline: 0.5 × 1600 × 900 → 480 × 800.
  const int64_t img_h = 480, img_w = 800, batch = p.get_int("--batch");
  auto frame = to_device(models::make_synthetic_frame(batch, cams, img_h, img_w), device);
  torch::NoGradGuard ng;
  for (int i = 0; i < warmup; ++i) model->forward(frame, {});
  std::vector<double> ms;
  for (int i = 0; i < iters; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    auto out = model->forward(frame, {});
    out.points.sum().item<float>();  // synchronise
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                     .count());
  }
  std::sort(ms.begin(), ms.end());
  double mean = 0;
  for (double v : ms) mean += v / static_cast<double>(ms.size());
  std::cout << std::fixed << std::setprecision(1) << cfg.name << ": device " << device.str()
            << ", threads " << at::get_num_threads() << ", batch " << batch << ", cameras "
            << cams << " x " << img_h << "x" << img_w << ", warm-up " << warmup << ", iters "
            << iters << "\n  parameters " << params << " (" << trainable << " trainable)"
            << "\n  model-only latency mean " << mean << " ms, median " << ms[ms.size() / 2]
            << " ms, FPS " << std::setprecision(2) << 1000.0 * static_cast<double>(batch) / mean
            << "\n";
  return 0;
}

}  // namespace dtcl::cli
