// dtcl bench: model-only latency / FPS of a config on random inputs (random
// or checkpoint weights) on the inference path (models/inference_mode.h),
// with --profile the operators by self time, the backbone's share and
// GFLOP/s and one large convolution's GFLOP/s; or the custom kernels against
// their references (--kernels).
#include <torch/torch.h>

#include <algorithm>
#include <iomanip>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/inference_flags.h"
#include "core/cpu_features.h"
#include "core/device.h"
#include "core/error.h"
#include "core/op_profile.h"
#include "core/stopwatch.h"
#include "core/threads.h"
#include "data/batch_device.h"
#include "data/camera_count.h"
#include "kernels/kernel_bench.h"
#include "models/dtcl_mapper.h"
#include "models/synthetic_frame.h"
#include "ops/kernel_impl.h"
#include "train/experiment_config.h"

namespace dtcl::cli {
namespace {

struct Timing {
  double mean_ms = 0, median_ms = 0, min_ms = 0;
};

Timing summarise(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  Timing r;
  for (double v : ms) r.mean_ms += v / static_cast<double>(ms.size());
  r.median_ms = ms[ms.size() / 2];
  r.min_ms = ms.front();
  return r;
}

/// `warmup` untimed then `iters` timed calls of `fn` (which returns a tensor
/// to synchronise on).
template <typename Fn>
Timing time_calls(int warmup, int iters, Fn&& fn) {
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> ms;
  for (int i = 0; i < iters; ++i) {
    const Stopwatch t;
    fn().sum().template item<float>();
    ms.push_back(t.seconds() * 1e3);
  }
  return summarise(std::move(ms));
}

/// --variants: "unfolded", "nchw" (folded NCHW fp32), "cl" (folded
/// channels-last fp32) or "bf16" (folded channels-last bf16).
models::InferenceOptions parse_variant(const std::string& v) {
  models::InferenceOptions o;
  if (v == "unfolded")
    o.fold_batchnorm = false;
  else if (v == "nchw")
    o.channels_last = false;
  else if (v == "bf16")
    o.precision = models::Precision::kBf16;
  else
    DTCL_CHECK(v == "cl", ErrorKind::kUsage, "--variants",
               "expected unfolded, nchw, cl or bf16, got '", v, "'");
  return o;
}

/// The variants timed round-robin, one forward each per round, so that a
/// shared machine's load falls on all of them alike; min is the least
/// disturbed figure.
void print_variants(models::DTCLMapper& model, const data::FrameBatch& frame,
                    const std::vector<std::string>& names, int warmup, int iters,
                    const c10::Device& device) {
  std::vector<models::InferenceOptions> opts;
  for (const auto& n : names) opts.push_back(parse_variant(n));
  std::vector<std::vector<double>> ms(opts.size());
  for (int round = 0; round < warmup + iters; ++round) {
    for (size_t v = 0; v < opts.size(); ++v) {
      models::prepare_inference(*model, opts[v], device);
      const Stopwatch t;
      model->forward(frame, {}).points.sum().item<float>();
      if (round >= warmup) ms[v].push_back(t.seconds() * 1e3);
    }
  }
  std::cout << "  variants, interleaved (" << iters << " rounds after " << warmup << "):\n";
  double base = 0;
  for (size_t v = 0; v < opts.size(); ++v) {
    const Timing t = summarise(ms[v]);
    if (v == 0) base = t.min_ms;
    std::cout << std::setprecision(1) << "    " << names[v] << " (" << models::describe(opts[v])
              << "): min " << t.min_ms << " ms, median " << t.median_ms << " ms, mean " << t.mean_ms
              << " ms; min " << std::setprecision(2) << base / t.min_ms << "x faster than "
              << names[0] << "\n";
  }
}

/// GFLOP/s (2 per multiply-accumulate) of one 3x3 256 -> 256 convolution
/// on 6 x 256 x 60 x 100 (a ResNet-50 layer2/3-sized workload, 21 GMAC),
/// best of `iters` after one warm-up, in the given dtype / memory format.
double single_conv_gflops(torch::ScalarType dtype, bool channels_last, int iters,
                          const c10::Device& device) {
  const auto fmt =
      channels_last ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
  const auto opt = torch::TensorOptions().dtype(dtype).device(device);
  const auto x = torch::randn({6, 256, 60, 100}, opt).contiguous(fmt);
  const auto w = (torch::randn({256, 256, 3, 3}, opt) * 0.02).contiguous(fmt);
  const double macs = conv_macs(x.sizes().vec(), w.sizes().vec(), {1}, {1}, {1});
  double best = 1e30;
  for (int i = 0; i <= iters; ++i) {
    const Stopwatch t;
    at::conv2d(x, w, {}, 1, 1).sum().item<float>();
    if (i > 0) best = std::min(best, t.seconds());
  }
  return 2e-9 * macs / best;
}

void print_profile(models::DTCLMapper& model, const data::FrameBatch& frame, double forward_ms,
                   int iters, int top, const c10::Device& device) {
  {
    OpProfile prof;
    model->forward(frame, {}).points.sum().item<float>();
    prof.stop();
    std::cout << "  one profiled forward: " << prof.recorded_ms() << " ms in recorded ops; top "
              << top << " by self time:\n";
    print_op_table(std::cout, prof.by_self_time(), top, prof.recorded_ms());
  }
  const auto images = frame.images.flatten(0, 1);
  double macs = 0;
  {
    OpProfile prof;
    model->backbone->forward(images);
    prof.stop();
    macs = prof.conv_macs();
  }
  const Timing bb = time_calls(1, iters, [&] { return model->backbone->forward(images).back(); });
  std::cout << std::setprecision(1) << "  backbone (ResNet-" << model->backbone->options().depth()
            << ", " << images.size(0) << " x " << images.size(2) << "x" << images.size(3)
            << "): " << bb.mean_ms << " ms = " << 100.0 * bb.mean_ms / forward_ms
            << "% of the forward; convolutions " << 1e-9 * macs << " GMAC = " << 2e-9 * macs
            << " GFLOP -> " << 2e-6 * macs / bb.mean_ms << " GFLOP/s\n";
  std::cout << "  single conv 3x3 256->256 on 6x256x60x100: fp32 NCHW "
            << single_conv_gflops(torch::kFloat, false, 3, device) << ", fp32 channels-last "
            << single_conv_gflops(torch::kFloat, true, 3, device);
  if (!device.is_cpu() || cpu_has_flag("avx512_bf16")) {
    std::cout << ", bf16 channels-last " << single_conv_gflops(torch::kBFloat16, true, 3, device);
  }
  std::cout << " GFLOP/s\n";
}

/// bf16 against fp32 on `frame`: the largest difference of a last-layer
/// score (sigmoid of the one-to-one logits) and of a last-layer point in
/// metres. Leaves the model prepared as `inference`.
void print_precision_check(models::DTCLMapper& model, const data::FrameBatch& frame,
                           const models::InferenceOptions& inference, const std::vector<double>& pc,
                           const c10::Device& device) {
  const auto pred = model->forward(frame, {});
  models::InferenceOptions fp32 = inference;
  fp32.precision = models::Precision::kFp32;
  models::prepare_inference(*model, fp32, device);
  const auto ref = model->forward(frame, {});
  models::prepare_inference(*model, inference, device);
  const auto score = [](const models::MapPredictions& p) { return p.cls_logits[-1].sigmoid(); };
  const auto scale = torch::tensor({pc[2] - pc[0], pc[3] - pc[1]}, ref.points.options());
  const double d_score = (score(pred) - score(ref)).abs().max().item<double>();
  const auto d_points = ((pred.points[-1] - ref.points[-1]) * scale).abs();
  std::cout << std::setprecision(4) << "  " << models::to_string(inference.precision)
            << " vs fp32 on this frame: max |score difference| " << d_score
            << "; |point difference| max " << d_points.max().item<double>() << " m, median "
            << d_points.median().item<double>() << " m\n";
}

}  // namespace

int run_bench(const Args& args) {
  ArgParser p("bench", "Latency and FPS of a config (model only), or of the custom kernels.");
  p.positional("CONFIG", "config file", false);
  p.positional("CKPT", "model weights saved with torch::save (random weights if omitted)", false);
  p.flag("--kernels", "benchmark each custom kernel against its reference");
  p.flag("--params-only", "build the model, print its parameter counts and stop (no forward)");
  p.flag("--profile",
         "also print the top operators of a forward by self time, the backbone's "
         "share and GFLOP/s, and one large convolution's GFLOP/s");
  p.option("--top", "N", "operators listed by --profile", "20");
  p.option("--variants", "V1,V2,..",
           "also time these inference variants round-robin: unfolded, nchw, cl, bf16");
  p.option("--iters", "N", "timed iterations", "10");
  p.option("--warmup", "N", "warm-up iterations", "2");
  p.option("--batch", "N", "samples per forward", "1");
  p.option("--device", "cpu|cuda:N", "device", "cpu");
  add_inference_options(p);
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
  const models::InferenceOptions inference = read_inference_options(p);
  auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
  if (p.num_pos() >= 2) torch::load(model, p.pos(1));
  model->to(device);
  const auto [params, trainable] = models::count_parameters(*model);
  if (p.has("--params-only")) {
    std::cout << cfg.name << ": parameters " << params << " (" << trainable << " trainable)\n";
    return 0;
  }
  models::prepare_inference(*model, inference, device);
  const int64_t cams = data::num_cameras(cfg.data);
  // The padded network input of the reference pipeline: 0.5 × 1600 × 900 → 480 × 800.
  const int64_t img_h = 480, img_w = 800, batch = p.get_int("--batch");
  auto frame = data::to_device(models::make_synthetic_frame(batch, cams, img_h, img_w), device);
  torch::NoGradGuard ng;
  std::cout << runtime_summary() << "; kernels: " << ops::kernel_threads() << " threads\n";
  const Timing t = time_calls(warmup, iters, [&] { return model->forward(frame, {}).points; });
  std::cout << std::fixed << std::setprecision(1) << cfg.name << ": device " << device.str()
            << ", threads " << at::get_num_threads() << ", batch " << batch << ", cameras " << cams
            << " x " << img_h << "x" << img_w << ", warm-up " << warmup << ", iters " << iters
            << ", " << models::describe(inference) << "\n  parameters " << params << " ("
            << trainable << " trainable)"
            << "\n  model-only latency mean " << t.mean_ms << " ms, median " << t.median_ms
            << " ms, min " << t.min_ms << " ms, FPS " << std::setprecision(2)
            << 1000.0 * static_cast<double>(batch) / t.mean_ms << "\n";
  if (p.has("--variants")) {
    print_variants(model, frame, p.get_list("--variants"), warmup, iters, device);
    models::prepare_inference(*model, inference, device);
  }
  if (inference.precision != models::Precision::kFp32) {
    print_precision_check(model, frame, inference, cfg.data.pc_range, device);
  }
  if (p.has("--profile")) {
    print_profile(model, frame, t.mean_ms, iters, p.get_int("--top"), device);
  }
  return 0;
}

}  // namespace dtcl::cli
