#include "train/trainer.h"

#include <ATen/autocast_mode.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "core/error.h"
#include "core/log.h"
#include "core/metrics_writer.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/stopwatch.h"
#include "train/checkpoint.h"
#include "train/grad_clip.h"
#include "train/lr_schedule.h"
#include "train/optimizer.h"
#include "train/signals.h"
#include "train/tfevents.h"

namespace dtcl::train {
namespace {

/// The sample order of one epoch: dtcl::shuffle of 0..n-1, seeded by
/// (seed, epoch).
std::vector<int64_t> epoch_permutation(int64_t n, int64_t seed, int64_t epoch) {
  std::vector<int64_t> perm(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = i;
  std::mt19937_64 rng(static_cast<uint64_t>(seed) * 0x9E3779B97F4A7C15ull +
                      static_cast<uint64_t>(epoch) + 1);
  shuffle(perm, rng);
  return perm;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

}  // namespace

std::vector<int64_t> shard_indices(int64_t num_samples, int64_t seed, int64_t iter,
                                   int64_t iters_per_epoch, int micro, int accumulate,
                                   int rank, int world_size, int batch_size) {
  const int64_t epoch = iter / iters_per_epoch;
  const int64_t step = iter % iters_per_epoch;
  const auto perm = epoch_permutation(num_samples, seed, epoch);
  const int64_t per_step = static_cast<int64_t>(accumulate) * world_size * batch_size;
  const int64_t start = step * per_step + static_cast<int64_t>(micro) * world_size * batch_size +
                        static_cast<int64_t>(rank) * batch_size;
  TORCH_CHECK(start + batch_size <= num_samples, "shard_indices: step ", iter,
              " runs past the epoch");
  return std::vector<int64_t>(perm.begin() + start, perm.begin() + start + batch_size);
}

Trainer::Trainer(TrainerOptions opts, TrainTask& task, Distributed& dist)
    : opts_(std::move(opts)), task_(task), dist_(dist) {}

TrainResult Trainer::run() {
  const TrainConfig& cfg = opts_.cfg;
  const bool is_main = dist_.is_main();
  const int W = dist_.world_size(), B = opts_.batch_size, A = cfg.accumulate;
  const int64_t effective_batch = static_cast<int64_t>(W) * B * A;
  const int64_t n = task_.num_train_samples();
  const int64_t ipe = n / effective_batch;
  DTCL_CHECK(ipe >= 1, ErrorKind::kConfig, "data.batch_size",
             "the training split has ", n, " samples, fewer than one effective batch of ",
             effective_batch, " (world size ", W, " x batch ", B, " x accumulate ", A, ")");
  LrSchedule schedule(cfg.schedule, ipe, cfg.epochs);
  const int64_t total = schedule.total_iters();

  double base_lr = cfg.optimizer.lr;
  if (cfg.optimizer.reference_batch > 0) {
    base_lr *= static_cast<double>(effective_batch) / cfg.optimizer.reference_batch;
  }
  if (cfg.deterministic) at::globalContext().setDeterministicAlgorithms(true, /*warn_only=*/true);

  torch::nn::Module& model = task_.model();
  auto groups = make_param_groups(model, cfg.optimizer, base_lr);
  auto opt = build_adamw(groups, cfg.optimizer);
  std::vector<torch::Tensor> params;
  for (const auto& g : groups) params.insert(params.end(), g.params.begin(), g.params.end());

  TrainResult result;
  result.total_iters = total;
  std::unique_ptr<CheckpointManager> ckpts;
  if (!opts_.work_dir.empty()) {
    ckpts = std::make_unique<CheckpointManager>(opts_.work_dir + "/checkpoints",
                                                cfg.checkpoint.keep_last);
  }

  // Resume.
  CheckpointMeta meta;
  meta.config_yaml = opts_.config_yaml;
  meta.config_hash = opts_.config_hash;
  meta.dataset_hash = task_.dataset_hash();
  meta.command_line = opts_.command_line;
  std::string resume_path;
  if (opts_.resume == "auto") {
    if (ckpts) {
      if (auto latest = ckpts->latest_intact(/*warn=*/is_main)) resume_path = *latest;
    }
    if (resume_path.empty() && is_main) log::info("resume auto: no checkpoint yet, starting fresh");
  } else if (!opts_.resume.empty()) {
    resume_path = opts_.resume;
  }
  int64_t iter = 0;
  if (!resume_path.empty()) {
    const CheckpointMeta loaded = load_checkpoint(resume_path, model, opt.get());
    if (!loaded.config_hash.empty() && loaded.config_hash != opts_.config_hash && is_main) {
      log::warn("resuming ", resume_path, " written with config hash ", loaded.config_hash,
                ", this run's config hash is ", opts_.config_hash);
    }
    if (!loaded.dataset_hash.empty() && loaded.dataset_hash != meta.dataset_hash && is_main) {
      log::warn("resuming ", resume_path, " trained on dataset ", loaded.dataset_hash,
                ", this run's dataset is ", meta.dataset_hash);
    }
    iter = loaded.iter;
    meta.eval = loaded.eval;
    meta.best_map = loaded.best_map;
    if (is_main) log::info("resumed from ", resume_path, " at iteration ", iter);
  }
  result.start_iter = iter;
  dist_.broadcast_parameters(model);

  std::unique_ptr<MetricsWriter> metrics;
  std::unique_ptr<TfEventsWriter> tb;
  if (is_main && opts_.write_logs && !opts_.work_dir.empty()) {
    metrics = std::make_unique<MetricsWriter>(opts_.work_dir + "/metrics.jsonl");
    tb = std::make_unique<TfEventsWriter>(opts_.work_dir + "/tb");
  }
  if (is_main) {
    log::info("effective batch ", effective_batch, " = world size ", W, " x batch ", B,
              " x accumulate ", A, "; lr ", fmt(base_lr),
              cfg.optimizer.reference_batch > 0
                  ? " (scaled from " + fmt(cfg.optimizer.lr) + " at batch " +
                        std::to_string(cfg.optimizer.reference_batch) + ")"
                  : std::string(" (as configured)"),
              "; ", total, " iterations (", ipe, " per epoch x ", cfg.epochs, " epochs)");
    for (const auto& g : groups) {
      log::info("  param group ", g.name, ": ", g.params.size(), " tensors, lr ", fmt(g.base_lr),
                ", weight decay ", fmt(g.weight_decay));
    }
  }

  StopSignals::install();
  NonFiniteGuard guard(cfg.nonfinite_patience);
  const Stopwatch since_start;
  Progress bar("train", total - iter);
  const bool amp = cfg.amp;
  if (amp) {
    DTCL_CHECK(params.front().is_cuda(), ErrorKind::kConfig, "train.amp",
               "mixed precision needs a CUDA device; the model is on ",
               params.front().device().str());
  }
  // Static loss scale as in the release (fp16, 512); overflowing steps are
  // caught by the non-finite guard on the gradient norm.
  const double loss_scale = amp ? 512.0 : 1.0;
  double window_data = 0, window_total = 0;
  int64_t window_iters = 0;
  bool projected = false;

  auto save = [&](bool best) {
    if (!ckpts) return;
    meta.iter = iter;
    meta.epoch = iter / ipe;
    if (is_main) {
      result.last_checkpoint = ckpts->save(model, opt.get(), meta);
      if (best) ckpts->save_best(model, opt.get(), meta);
    }
    dist_.barrier();
  };
  auto evaluate = [&]() {
    torch::NoGradGuard ng;
    model.eval();
    nlohmann::json ev = task_.evaluate(dist_);
    model.train();
    if (ev.is_null()) return false;
    ev["iter"] = iter;
    ev["epoch"] = iter / ipe;
    result.last_eval = ev;
    meta.eval = ev;
    bool best = false;
    if (ev.contains("mAP") && ev["mAP"].is_number()) {
      const double m = ev["mAP"].get<double>();
      if (m > meta.best_map) {
        meta.best_map = m;
        best = cfg.checkpoint.save_best;
      }
      if (is_main) {
        log::info("eval at iteration ", iter, ": mAP ", fmt(m));
        if (tb) tb->add_scalar("val/mAP", m, iter);
      }
    }
    if (metrics) {
      nlohmann::json rec = ev;
      rec["kind"] = "eval";
      metrics->write(rec);
    }
    // Rank 0's decision counts: every rank must agree on whether a
    // checkpoint (with its barrier) follows.
    return dist_.allreduce_sum(is_main && best ? 1.0 : 0.0) > 0;
  };

  // This rank's sample indices of micro-batch a of step `step`.
  auto shard_of = [&](int64_t step, int a) {
    return BatchRequest{shard_indices(n, opts_.seed, step, ipe, a, A, dist_.rank(), W, B),
                        step / ipe};
  };

  model.train();
  while (iter < total) {
    const Stopwatch iter_time;
    double data_s = 0;
    std::vector<double> term_sums;
    std::vector<std::string> term_names;
    double total_sum = 0;
    opt->zero_grad();
    for (int a = 0; a < A; ++a) {
      const auto idx = shard_of(iter, a);
      const Stopwatch data_time;
      task_.load(idx);
      data_s += data_time.seconds();
      if (a + 1 < A) task_.prefetch(shard_of(iter, a + 1));
      else if (iter + 1 < total) task_.prefetch(shard_of(iter + 1, 0));
      LossTerms lt;
      {
        if (amp) at::autocast::set_enabled(true);
        lt = task_.forward_loss(dist_);
        if (amp) {
          at::autocast::set_enabled(false);
          at::autocast::clear_cache();
        }
      }
      TORCH_CHECK(lt.total.defined() && lt.total.numel() == 1,
                  "Trainer: forward_loss must return a scalar total loss");
      const double tv = lt.total.item<double>();
      if (std::isfinite(tv)) (lt.total * (loss_scale / A)).backward();
      total_sum += tv / A;
      if (term_names.empty()) {
        for (const auto& [name, t] : lt.terms) term_names.push_back(name);
        term_sums.assign(term_names.size(), 0.0);
      }
      for (size_t k = 0; k < lt.terms.size() && k < term_sums.size(); ++k) {
        term_sums[k] += lt.terms[k].second.detach().item<double>() / A;
      }
    }
    dist_.allreduce_gradients(params);
    if (loss_scale != 1.0) {
      torch::NoGradGuard ng;
      for (auto& p : params) {
        if (p.grad().defined()) p.grad().div_(loss_scale);
      }
    }
    const double grad_norm = clip_grad_global_norm(params, cfg.clip_grad_norm);

    // One all-reduce carries the logged terms and the stop votes, so every
    // rank takes the same decision.
    std::vector<double> shared = term_sums;
    shared.push_back(total_sum);
    shared.push_back(StopSignals::requested() ? 1.0 : 0.0);
    const bool over_budget = cfg.time_budget_minutes > 0 &&
                             since_start.seconds() > cfg.time_budget_minutes * 60.0;
    shared.push_back(over_budget ? 1.0 : 0.0);
    shared = dist_.allreduce_sum(shared);
    for (auto& v : shared) v /= W;
    const bool stop_signal = shared[shared.size() - 2] > 0;
    const bool stop_budget = shared[shared.size() - 1] > 0;
    const double total_avg = shared[term_sums.size()];

    std::vector<std::pair<std::string, double>> check;
    for (size_t k = 0; k < term_names.size(); ++k) check.emplace_back(term_names[k], shared[k]);
    check.emplace_back("total", total_avg);
    check.emplace_back("grad_norm", grad_norm);
    if (guard.check(iter, check)) {
      set_group_lrs(*opt, groups, schedule.factor(iter));
      opt->step();
    } else {
      ++result.skipped_steps;
    }
    result.losses.push_back(total_avg);
    ++iter;
    result.end_iter = iter;
    const double iter_s = iter_time.seconds();
    result.data_seconds += data_s;
    window_data += data_s;
    window_total += iter_s;
    ++window_iters;

    if (is_main) {
      std::string post = "loss " + fmt(total_avg);
      for (size_t k = 0; k < term_names.size(); ++k) post += " " + term_names[k] + " " + fmt(shared[k]);
      post += " | data " + std::to_string(static_cast<int>(100 * data_s / std::max(iter_s, 1e-9))) + "%";
      bar.set_postfix(post);
      bar.advance();
      if (!projected && iter - result.start_iter >= 3) {
        const double per_it = since_start.seconds() / static_cast<double>(iter - result.start_iter);
        log::info("projected wall time ", format_duration(per_it * static_cast<double>(total - iter)),
                  " for the remaining ", total - iter, " iterations (", fmt(per_it),
                  " s/it, evaluation excluded)");
        projected = true;
      }
      // The last step of a run is always logged, however it ends.
      const bool last_step = iter == total || stop_signal || stop_budget ||
                             (cfg.max_iters > 0 && iter - result.start_iter >= cfg.max_iters);
      if (iter % cfg.log_interval == 0 || last_step) {
        const double lr = base_lr * schedule.factor(iter - 1);
        nlohmann::json rec = {{"kind", "train"}, {"iter", iter}, {"epoch", (iter - 1) / ipe},
                              {"loss", total_avg}, {"lr", lr}, {"grad_norm", grad_norm},
                              {"s_per_iter", window_total / static_cast<double>(window_iters)},
                              {"data_share", window_total > 0 ? window_data / window_total : 0.0}};
        for (size_t k = 0; k < term_names.size(); ++k) rec[term_names[k]] = shared[k];
        if (metrics) metrics->write(rec);
        if (tb) {
          tb->add_scalar("train/loss", total_avg, iter);
          tb->add_scalar("train/lr", lr, iter);
          tb->add_scalar("train/grad_norm", grad_norm, iter);
          for (size_t k = 0; k < term_names.size(); ++k) {
            tb->add_scalar("train/" + term_names[k], shared[k], iter);
          }
        }
        window_data = window_total = 0;
        window_iters = 0;
      }
    }

    const bool epoch_end = iter % ipe == 0;
    const int64_t epochs_done = iter / ipe;
    bool best = false;
    const bool evaluated = epoch_end && iter < total && cfg.eval_interval > 0 &&
                           epochs_done % cfg.eval_interval == 0;
    if (evaluated) best = evaluate();
    const bool stop_iters = cfg.max_iters > 0 && iter - result.start_iter >= cfg.max_iters;
    const bool stopping = stop_signal || stop_budget || stop_iters;
    if (iter < total && !stopping &&
        ((epoch_end && epochs_done % cfg.checkpoint.interval_epochs == 0) ||
         (cfg.checkpoint.interval_iters > 0 && iter % cfg.checkpoint.interval_iters == 0) ||
         best)) {
      save(best);
    }
    if (stopping && iter < total) {
      bar.finish();
      // A run stopped by its time budget or max_iters is scored like a
      // finished one, so best-by-mAP also considers its last weights; a
      // signal only saves (the user wants out now).
      const bool final_best = !stop_signal && cfg.eval_interval > 0 && !evaluated && evaluate();
      save(final_best || best);
      if (stop_signal) {
        result.interrupted = true;
        if (is_main) {
          log::warn("stopped by signal ", StopSignals::signal_number(), " at iteration ", iter,
                    "; checkpoint ", result.last_checkpoint, "; continue with --resume auto");
        }
      } else if (is_main) {
        log::info("stopped at iteration ", iter, " of ", total,
                  stop_budget ? " (time budget reached)" : " (max_iters reached)",
                  "; continue with --resume auto");
      }
      result.wall_seconds = since_start.seconds();
      return result;
    }
  }
  bar.finish();
  const bool best = evaluate();
  save(best);
  result.completed = true;
  result.wall_seconds = since_start.seconds();
  return result;
}

}  // namespace dtcl::train
