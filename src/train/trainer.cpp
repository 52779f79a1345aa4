#include "train/trainer.h"

#include <memory>

#include "core/error.h"
#include "core/log.h"
#include "core/stopwatch.h"
#include "train/checkpoint.h"
#include "train/eval_checkpoint_policy.h"
#include "train/lr_schedule.h"
#include "train/signals.h"
#include "train/step_logger.h"
#include "train/step_runner.h"
#include "train/stop_policy.h"

namespace dtcl::train {
namespace {

void log_stop(StopReason reason, int64_t iter, int64_t total, const std::string& checkpoint) {
  if (reason == StopReason::kSignal) {
    log::warn("stopped by signal ", StopSignals::signal_number(), " at iteration ", iter,
              "; checkpoint ", checkpoint, "; continue with --resume auto");
  } else {
    log::info("stopped at iteration ", iter, " of ", total,
              reason == StopReason::kTimeBudget ? " (time budget reached)" : " (max_iters reached)",
              "; continue with --resume auto");
  }
}

/// What the step logger of a run from `start_iter` needs.
StepLoggerOptions logger_options(const TrainerOptions& opts, bool is_main, int64_t start_iter,
                                 int64_t total, int64_t iters_per_epoch, double lr) {
  StepLoggerOptions lo;
  lo.is_main = is_main;
  lo.work_dir = opts.work_dir;
  lo.write_files = opts.write_logs;
  lo.log_interval = opts.cfg.log_interval;
  lo.start_iter = start_iter;
  lo.total_iters = total;
  lo.iters_per_epoch = iters_per_epoch;
  lo.base_lr = lr;
  return lo;
}

}  // namespace

Trainer::Trainer(TrainerOptions opts, TrainTask& task, Distributed& dist)
    : opts_(std::move(opts)), task_(task), dist_(dist) {}

double Trainer::base_lr(const ShardLayout& layout) const {
  const OptimizerConfig& o = opts_.cfg.optimizer;
  if (o.reference_batch <= 0) return o.lr;
  return o.lr * static_cast<double>(layout.samples_per_step()) / o.reference_batch;
}

void Trainer::log_setup(const ShardLayout& layout, double lr, int64_t total,
                        const std::vector<ParamGroup>& groups) const {
  const TrainConfig& cfg = opts_.cfg;
  log::info("effective batch ", layout.samples_per_step(), " = world size ", layout.world_size,
            " x batch ", layout.batch_size, " x accumulate ", layout.accumulate, "; lr ",
            log_number(lr),
            cfg.optimizer.reference_batch > 0
                ? " (scaled from " + log_number(cfg.optimizer.lr) + " at batch " +
                      std::to_string(cfg.optimizer.reference_batch) + ")"
                : std::string(" (as configured)"),
            "; ", total, " iterations (", layout.iters_per_epoch(), " per epoch x ", cfg.epochs,
            " epochs)");
  for (const auto& g : groups) {
    log::info("  param group ", g.name, ": ", g.params.size(), " tensors, lr ",
              log_number(g.base_lr), ", weight decay ", log_number(g.weight_decay));
  }
}

TrainResult Trainer::run() {
  const TrainConfig& cfg = opts_.cfg;
  const bool is_main = dist_.is_main();
  const ShardLayout layout{task_.num_train_samples(), opts_.seed, opts_.batch_size, cfg.accumulate,
                           dist_.world_size()};
  layout.check();
  const int64_t ipe = layout.iters_per_epoch();
  const LrSchedule schedule(cfg.schedule, ipe, cfg.epochs);
  const int64_t total = schedule.total_iters();
  const double lr = base_lr(layout);
  if (cfg.deterministic) at::globalContext().setDeterministicAlgorithms(true, /*warn_only=*/true);

  torch::nn::Module& model = task_.model();
  const auto groups = make_param_groups(model, cfg.optimizer, lr);
  auto opt = build_adamw(groups, cfg.optimizer);
  std::unique_ptr<CheckpointManager> ckpts;
  if (!opts_.work_dir.empty()) {
    ckpts = std::make_unique<CheckpointManager>(opts_.work_dir + "/checkpoints",
                                                cfg.checkpoint.keep_last);
  }
  CheckpointMeta meta;
  meta.config_yaml = opts_.config_yaml;
  meta.config_hash = opts_.config_hash;
  meta.dataset_hash = task_.dataset_hash();
  meta.command_line = opts_.command_line;

  TrainResult result;
  result.total_iters = total;
  int64_t iter = resume_run(opts_.resume, ckpts.get(), model, opt.get(), meta, is_main);
  // mmdet's order: a resumed run takes everything from its checkpoint;
  // load_from only seeds the weights of a fresh one.
  if (iter == 0 && !cfg.load_from.empty()) load_from(cfg.load_from, model, is_main);
  result.start_iter = iter;
  dist_.broadcast_parameters(model);

  StepLogger logger(logger_options(opts_, is_main, iter, total, ipe, lr), schedule);
  if (is_main) log_setup(layout, lr, total, groups);

  StopSignals::install();
  const Stopwatch since_start;
  const StopPolicy stop(cfg, iter);
  StepRunner step(task_, dist_, cfg, layout, groups, *opt, schedule);
  EvalCheckpointPolicy policy(task_, dist_, cfg, ipe, ckpts.get(), opt.get(), meta, logger);
  auto finish = [&](TrainResult& r) {
    r.last_eval = policy.last_eval();
    r.last_checkpoint = policy.last_checkpoint();
    r.wall_seconds = since_start.seconds();
    return r;
  };

  model.train();
  if (cfg.max_iters > 0 && iter >= cfg.max_iters) {
    // A resumed run that already reached train.max_iters (the run's count).
    result.end_iter = iter;
    if (is_main) log_stop(StopReason::kMaxIters, iter, total, "(none written)");
    return finish(result);
  }
  while (iter < total) {
    const StepStats s = step.run(iter, total, stop);
    task_.after_step(s.term_names, s.terms, s.total);
    if (!s.stepped) ++result.skipped_steps;
    result.losses.push_back(s.total);
    result.data_seconds += s.data_seconds;
    result.end_iter = ++iter;
    const StopReason reason = stop.decide(s.votes, iter);
    // The last step of a run is always logged, however it ends.
    logger.step(iter, s, iter == total || reason != StopReason::kNone);
    if (iter == total) break;
    const auto periodic = policy.after_step(iter, reason != StopReason::kNone);
    if (reason == StopReason::kNone) continue;
    logger.finish();
    policy.at_stop(iter, reason, periodic);
    result.interrupted = reason == StopReason::kSignal;
    if (is_main) log_stop(reason, iter, total, policy.last_checkpoint());
    return finish(result);
  }
  logger.finish();
  policy.at_end(iter);
  result.completed = true;
  return finish(result);
}

}  // namespace dtcl::train
