// Training-step benchmark: seconds per iteration of a config's full
// DTCLMapper step (the wait for the batch, built in the background as in
// training, history forward without gradient, current
// forward, Criterion, backward, AdamW), split into phases, with the
// data-wait share and the peak resident memory.
//
//   dtcl_bench_train CONFIG [--iters N] [--warmup N] [--set KEY=VALUE ...]
//                    [--weights CKPT] [--profile trace.json] [--op-shapes N]
//
// CONFIG needs a dataset: a synthetic one works for every config, e.g.
//   dtcl synth --out /tmp/s --scenes 4
//   dtcl_bench_train /tmp/s/config.yaml                          # the tiny config
//   dtcl_bench_train configs/dtcl_b_nusc.yaml --iters 2 --warmup 1
//       --set data.root=/tmp/s --set data.version=v1.0-mini
//       --set data.splits_file=/tmp/s/splits.json --set data.train_split=train
// --profile writes a chrome://tracing file of the timed iterations (libtorch's
// legacy profiler: one event per ATen op); --op-shapes N prints, for the
// forward (history and current frames, and the loss) and the backward
// separately, the N ops (name and input shapes) with the largest self time
// (core/op_profile.h; the backward's rows are autograd nodes such as
// ConvolutionBackward0 and the ATen ops they call). --weights
// starts from a checkpoint's model weights (a trained model's step costs
// differ from a fresh one's: more confident predictions reach the losses).
#include <sys/resource.h>
#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "core/allocator.h"
#include "core/error.h"
#include "core/op_profile.h"
#include "core/stopwatch.h"
#include "core/threads.h"
#include "models/history_unroll.h"
#include "train/checkpoint.h"
#include "train/experiment_config.h"
#include "train/map_task.h"
#include "train/method_rules.h"
#include "train/optimizer.h"

namespace {

double peak_rss_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // KiB on Linux
}

struct Phases {
  double load = 0, forward = 0, loss = 0, backward = 0, step = 0;
  double total() const { return load + forward + loss + backward + step; }
  Phases& operator+=(const Phases& o) {
    load += o.load;
    forward += o.forward;
    loss += o.loss;
    backward += o.backward;
    step += o.step;
    return *this;
  }
};

int run(int argc, char** argv) {
  std::string config, profile, weights;
  int iters = 5, warmup = 1, op_shapes = 0;
  std::vector<std::string> sets;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      DTCL_CHECK(i + 1 < argc, dtcl::ErrorKind::kUsage, a, "expects a value");
      return argv[++i];
    };
    if (a == "--iters")
      iters = std::stoi(next());
    else if (a == "--warmup")
      warmup = std::stoi(next());
    else if (a == "--set")
      sets.push_back(next());
    else if (a == "--profile")
      profile = next();
    else if (a == "--weights")
      weights = next();
    else if (a == "--op-shapes")
      op_shapes = std::stoi(next());
    else if (!a.empty() && a[0] == '-')
      DTCL_FAIL(dtcl::ErrorKind::kUsage, a, "unknown option");
    else
      config = a;
  }
  DTCL_CHECK(!config.empty(), dtcl::ErrorKind::kUsage, "dtcl_bench_train",
             "usage: dtcl_bench_train CONFIG [--iters N] [--warmup N] [--set K=V] [--weights CKPT] "
             "[--profile F] [--op-shapes N]");
  DTCL_CHECK(iters >= 1 && warmup >= 0, dtcl::ErrorKind::kUsage, "--iters",
             "needs --iters >= 1 and --warmup >= 0");
  const auto rc = dtcl::train::load_experiment(config, sets);
  const auto& cfg = rc.config;
  dtcl::configure_threads(static_cast<int>(cfg.train.num_threads));
  dtcl::retain_freed_memory();  // as dtcl train does (train/run_training.cpp)
  const c10::Device device(c10::kCPU);
  torch::manual_seed(static_cast<uint64_t>(cfg.seed));
  dtcl::train::MapTask task(cfg, device);
  dtcl::losses::Criterion criterion(dtcl::train::criterion_options(cfg));
  auto& model = task.mapper();
  if (!weights.empty()) dtcl::train::load_model_weights(weights, *model);
  model->train();
  const auto groups =
      dtcl::train::make_param_groups(*model, cfg.train.optimizer, cfg.train.optimizer.lr);
  auto opt = dtcl::train::build_adamw(groups, cfg.train.optimizer);
  const int64_t n = task.num_train_samples();
  const int64_t B = cfg.data.batch_size;

  const auto request = [&](int it) {
    std::vector<int64_t> idx;
    for (int64_t b = 0; b < B; ++b) idx.push_back((it * B + b) % n);
    return dtcl::train::BatchRequest{idx, 0};
  };
  Phases sum;
  std::unique_ptr<torch::autograd::profiler::RecordProfile> prof;
  // Op tables of the timed iterations: [0] forward and loss, [1] backward.
  std::vector<dtcl::OpStat> op_tables[2];
  double op_ms[2] = {0, 0};
  std::unique_ptr<dtcl::OpProfile> ops;
  const auto record_ops = [&](bool timed) {
    if (timed && op_shapes > 0) ops = std::make_unique<dtcl::OpProfile>();
  };
  const auto keep_ops = [&](int table) {
    if (!ops) return;
    ops->stop();
    op_ms[table] += ops->recorded_ms();
    dtcl::merge_op_stats(op_tables[table], ops->by_self_time());
    ops.reset();
  };
  for (int it = 0; it < warmup + iters; ++it) {
    if (it == warmup && !profile.empty()) {
      prof = std::make_unique<torch::autograd::profiler::RecordProfile>(profile);
    }
    const bool timed = it >= warmup;
    Phases ph;
    dtcl::Stopwatch t;
    task.begin_step();
    task.load(request(it));
    // As the trainer's step runner: the next batch is built in the
    // background while this step computes, so `load` is the wait for it.
    task.prefetch(request(it + 1));
    ph.load = t.lap();
    record_ops(timed);
    std::vector<dtcl::models::MapPredictions> hist;
    const auto pred = dtcl::models::forward_with_history(
        model, task.batch(), dtcl::train::losses_read_history(cfg) ? &hist : nullptr,
        dtcl::train::training_forward_options(cfg));
    ph.forward = t.lap();
    auto terms = criterion(pred, hist, task.batch());
    ph.loss = t.lap();
    keep_ops(0);
    opt->zero_grad();
    record_ops(timed);
    terms.losses.total.backward();
    ph.backward = t.lap();
    keep_ops(1);
    opt->step();
    ph.step = t.lap();
    if (timed) sum += ph;
    std::printf(
        "  iter %d%s: %.3f s (load %.3f, forward %.3f, loss %.3f, backward %.3f, step %.3f)\n", it,
        it < warmup ? " (warm-up)" : "", ph.total(), ph.load, ph.forward, ph.loss, ph.backward,
        ph.step);
  }
  prof.reset();
  if (op_shapes > 0) {
    const char* phase[2] = {"forward (history, current, loss)", "backward"};
    for (int k = 0; k < 2; ++k) {
      std::printf("  %s ops of the %d timed iterations by self time (%.0f ms recorded):\n",
                  phase[k], iters, op_ms[k]);
      dtcl::print_op_table(std::cout, op_tables[k], op_shapes, op_ms[k]);
    }
  }
  const double k = 1.0 / iters;
  std::printf("%s: threads %d, batch %lld, history %lld, %d timed iterations after %d warm-up\n",
              cfg.name.c_str(), at::get_num_threads(), static_cast<long long>(B),
              static_cast<long long>(cfg.data.history_frames), iters, warmup);
  std::printf(
      "  %.3f s/iter: load %.3f (data-wait share %.1f%%), forward %.3f, loss %.3f, "
      "backward %.3f, optimizer %.3f\n",
      sum.total() * k, sum.load * k, 100.0 * sum.load / sum.total(), sum.forward * k, sum.loss * k,
      sum.backward * k, sum.step * k);
  std::printf("  peak RSS %.0f MiB\n", peak_rss_mib());
  if (!profile.empty()) std::printf("  profile: %s\n", profile.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
