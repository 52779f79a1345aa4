// Training configuration (the `train:` section of a config file): optimiser
// and parameter groups, learning-rate schedule, clipping, accumulation,
// precision, checkpoints, evaluation, logging and robustness settings.
//
//   train:
//     epochs: 24
//     optimizer: {lr: 3.0e-4, weight_decay: 0.01, backbone_lr_mult: 0.1}
//     schedule: {warmup_iters: 500, warmup_ratio: 0.3333, min_lr_ratio: 1.0e-3, by_epoch: true}
//     clip_grad_norm: 35
#pragma once

#include <string>
#include <vector>

#include "core/config/schema.h"

namespace dtcl::train {

/// What train.amp runs in half precision.
enum class AmpScope {
  /// The image backbone and neck only, the rest (heads, losses) in fp32:
  /// MapTR's fp16 (auto_fp16 on extract_img_feat, force_fp32 on the head).
  kBackboneNeck,
  /// The whole forward, loss included.
  kForward,
};
DTCL_CONFIG_ENUM(AmpScope, {AmpScope::kBackboneNeck, "backbone_neck"},
                 {AmpScope::kForward, "forward"})

/// What the backbone and neck compute in on a CPU (train.precision).
enum class TrainPrecision {
  kFp32,
  /// CPU autocast to bfloat16 over the backbone and neck (the scope of
  /// MapTR's fp16), fp32 master weights, fp32 features onwards; needs AVX-512
  /// BF16.
  kBf16,
};
DTCL_CONFIG_ENUM(TrainPrecision, {TrainPrecision::kFp32, "fp32"}, {TrainPrecision::kBf16, "bf16"})

/// How the 3×3 convolutions of a training step run (ops/conv2d.h).
enum class TrainConvAlgorithm {
  /// oneDNN's Winograd F(4×4, 3×3) where it applies (float32, stride 1,
  /// channels multiples of 16, an AVX-512 CPU), direct elsewhere: about half
  /// the time of those layers, the same convolution to ~1e-6 relative.
  kWinograd,
  /// oneDNN's direct kernels everywhere, as at::conv2d runs them.
  kDirect,
};
DTCL_CONFIG_ENUM(TrainConvAlgorithm, {TrainConvAlgorithm::kWinograd, "winograd"},
                 {TrainConvAlgorithm::kDirect, "direct"})

struct OptimizerConfig {
  double lr = 3e-4;
  double weight_decay = 0.01;
  double backbone_lr_mult = 0.1;
  std::vector<double> betas{0.9, 0.999};
  double eps = 1e-8;
  /// Parameters whose name contains one of these strings form the backbone
  /// group (lr × backbone_lr_mult).
  std::vector<std::string> backbone_keys{"backbone"};
  /// mmcv's default optimiser constructor decays every parameter; these
  /// (off by default, as there) exempt norms and biases.
  bool no_decay_norm = false;       ///< no weight decay on normalisation weights
  bool no_decay_bias = false;       ///< no weight decay on biases
  bool no_decay_embedding = false;  ///< no weight decay on embeddings
  /// Scale lr linearly with effective batch / reference_batch (0 = off).
  int reference_batch = 0;

  template <class V>
  void visit(V& v) {
    v("lr", lr, "base learning rate (for the effective batch below)");
    v("weight_decay", weight_decay, "AdamW weight decay");
    v("backbone_lr_mult", backbone_lr_mult, "lr multiplier of the image backbone");
    v("betas", betas, "AdamW betas");
    v("eps", eps, "AdamW epsilon");
    v("backbone_keys", backbone_keys, "name substrings of backbone parameters");
    v("no_decay_norm", no_decay_norm, "no weight decay on norm weights");
    v("no_decay_bias", no_decay_bias, "no weight decay on biases");
    v("no_decay_embedding", no_decay_embedding, "no weight decay on embeddings");
    v("reference_batch", reference_batch,
      "effective batch the lr is given for; lr is scaled linearly (0 = no scaling)");
  }
  void validate(const config::Key& k) const {
    config::require_above(k / "lr", lr, 0);
    config::require_min(k / "weight_decay", weight_decay, 0);
    config::require_min(k / "backbone_lr_mult", backbone_lr_mult, 0);
    config::require(
        betas.size() == 2 && betas[0] >= 0 && betas[0] < 1 && betas[1] >= 0 && betas[1] < 1,
        k / "betas", "must be two values in [0, 1)");
    config::require_above(k / "eps", eps, 0);
    config::require_min(k / "reference_batch", reference_batch, 0);
  }
};

struct ScheduleConfig {
  int warmup_iters = 500;           ///< linear warm-up length in iterations (optimiser steps)
  double warmup_ratio = 1.0 / 3.0;  ///< lr factor at iteration 0 of the warm-up
  double min_lr_ratio = 1e-3;       ///< cosine floor as a fraction of the base lr
  bool by_epoch = true;             ///< cosine value updated per epoch (mmcv) or per iteration

  template <class V>
  void visit(V& v) {
    v("warmup_iters", warmup_iters, "linear warm-up iterations (0 = none)");
    v("warmup_ratio", warmup_ratio, "lr factor at the start of the warm-up");
    v("min_lr_ratio", min_lr_ratio, "cosine floor as a fraction of the base lr");
    v("by_epoch", by_epoch, "cosine updated per epoch (true) or per iteration");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "warmup_iters", warmup_iters, 0);
    config::require(warmup_ratio > 0 && warmup_ratio <= 1, k / "warmup_ratio",
                    "must be in (0, 1], got ", warmup_ratio);
    config::require(min_lr_ratio >= 0 && min_lr_ratio <= 1, k / "min_lr_ratio",
                    "must be in [0, 1], got ", min_lr_ratio);
  }
};

struct CheckpointConfig {
  int interval_epochs = 1;  ///< save every N epochs (and at the end)
  int interval_iters = 0;   ///< also save every N iterations (0 = off)
  int keep_last = 3;        ///< keep the newest N periodic checkpoints (0 = all)
  bool save_best = true;    ///< keep best.ckpt by validation mAP

  template <class V>
  void visit(V& v) {
    v("interval_epochs", interval_epochs, "save every N epochs");
    v("interval_iters", interval_iters, "also save every N iterations (0 = off)");
    v("keep_last", keep_last, "keep the newest N periodic checkpoints (0 = all)");
    v("save_best", save_best, "keep best.ckpt by validation mAP");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "interval_epochs", interval_epochs, 1);
    config::require_min(k / "interval_iters", interval_iters, 0);
    config::require_min(k / "keep_last", keep_last, 0);
  }
};

struct TrainConfig {
  int epochs = 24;
  int num_threads = 0;  ///< intra-op threads, 0 = all cores
  std::string device = "cpu";
  int accumulate = 1;            ///< forwards per optimiser step
  double clip_grad_norm = 35.0;  ///< global L2 norm; 0 = off
  bool amp = false;              ///< mixed precision (CUDA only)
  AmpScope amp_scope = AmpScope::kBackboneNeck;
  TrainPrecision precision = TrainPrecision::kFp32;  ///< the CPU's counterpart of amp
  TrainConvAlgorithm conv_algorithm = TrainConvAlgorithm::kWinograd;
  bool deterministic = false;
  int eval_interval = 2;           ///< evaluate every N epochs (0 = only at the end)
  int log_interval = 10;           ///< metrics.jsonl / TensorBoard every N steps
  int nonfinite_patience = 5;      ///< stop after K non-finite steps in a row
  double time_budget_minutes = 0;  ///< stop (and save) after this wall time; 0 = off
  int max_iters = 0;  ///< stop after optimiser step N of the run (resumes count on); 0 = off
  /// Start from this checkpoint's weights (ours, or converted from MapTR)
  /// with a fresh optimiser and schedule, as mmdet's load_from.
  std::string load_from;
  int dist_timeout_s = 300;  ///< collective timeout in distributed runs
  OptimizerConfig optimizer;
  ScheduleConfig schedule;
  CheckpointConfig checkpoint;

  template <class V>
  void visit(V& v) {
    v("epochs", epochs, "training epochs");
    v("num_threads", num_threads, "intra-op threads, 0 = all cores");
    v("device", device, "cpu | cuda | cuda:N");
    v("accumulate", accumulate, "gradient accumulation: forwards per optimiser step");
    v("clip_grad_norm", clip_grad_norm, "global L2 gradient-norm clip (0 = off)");
    v("amp", amp, "mixed precision on CUDA");
    v("amp_scope", amp_scope, "what amp autocasts: backbone_neck (MapTR) | forward");
    v("precision", precision,
      "fp32 | bf16: the backbone and neck in bfloat16 on a CPU with AVX-512 BF16");
    v("conv_algorithm", conv_algorithm,
      "winograd | direct: how the 3x3 convolutions of a training step run");
    v("deterministic", deterministic, "deterministic algorithms and seeded order");
    v("eval_interval", eval_interval, "evaluate every N epochs (0 = only at the end)");
    v("log_interval", log_interval, "log every N optimiser steps");
    v("nonfinite_patience", nonfinite_patience, "stop after K non-finite steps in a row");
    v("time_budget_minutes", time_budget_minutes, "stop and save after this time (0 = off)");
    v("max_iters", max_iters, "stop after optimiser step N of the run, resumes included (0 = off)");
    v("load_from", load_from, "start from this checkpoint's weights, fresh optimiser and schedule");
    v("dist_timeout_s", dist_timeout_s, "timeout of distributed collectives, seconds");
    v("optimizer", optimizer, "AdamW settings");
    v("schedule", schedule, "learning-rate schedule");
    v("checkpoint", checkpoint, "checkpointing");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "epochs", epochs, 1);
    config::require_min(k / "num_threads", num_threads, 0);
    config::require_min(k / "accumulate", accumulate, 1);
    config::require_min(k / "clip_grad_norm", clip_grad_norm, 0);
    config::require_min(k / "eval_interval", eval_interval, 0);
    config::require_min(k / "log_interval", log_interval, 1);
    config::require_min(k / "nonfinite_patience", nonfinite_patience, 1);
    config::require_min(k / "time_budget_minutes", time_budget_minutes, 0);
    config::require_min(k / "max_iters", max_iters, 0);
    config::require(precision == TrainPrecision::kFp32 || !amp, k / "precision",
                    "bf16 is the CPU's mixed precision; train.amp is CUDA's: set one of them");
    config::require_min(k / "dist_timeout_s", dist_timeout_s, 1);
  }
};

}  // namespace dtcl::train
