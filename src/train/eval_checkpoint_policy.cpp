#include "train/eval_checkpoint_policy.h"

namespace dtcl::train {

EvalCheckpointPolicy::EvalCheckpointPolicy(TrainTask& task, Distributed& dist,
                                           const TrainConfig& cfg, int64_t iters_per_epoch,
                                           CheckpointManager* ckpts, torch::optim::Optimizer* opt,
                                           CheckpointMeta& meta, StepLogger& logger)
    : task_(task),
      dist_(dist),
      cfg_(cfg),
      ipe_(iters_per_epoch),
      ckpts_(ckpts),
      opt_(opt),
      meta_(meta),
      logger_(logger) {}

bool EvalCheckpointPolicy::evaluate(int64_t iter) {
  torch::nn::Module& model = task_.model();
  nlohmann::json ev;
  {
    torch::NoGradGuard ng;
    model.eval();
    ev = task_.evaluate(dist_);
    model.train();
  }
  if (ev.is_null()) return false;
  ev["iter"] = iter;
  ev["epoch"] = iter / ipe_;
  last_eval_ = ev;
  meta_.eval = ev;
  bool best = false;
  if (ev.contains("mAP") && ev["mAP"].is_number()) {
    const double m = ev["mAP"].get<double>();
    if (m > meta_.best_map) {
      meta_.best_map = m;
      best = cfg_.checkpoint.save_best;
    }
  }
  logger_.eval(ev, iter);
  // Rank 0's decision counts: every rank must agree on whether a checkpoint
  // (with its barrier) follows.
  return dist_.allreduce_sum(dist_.is_main() && best ? 1.0 : 0.0) > 0;
}

void EvalCheckpointPolicy::save(int64_t iter, bool best) {
  if (!ckpts_) return;
  meta_.iter = iter;
  meta_.epoch = iter / ipe_;
  if (dist_.is_main()) {
    last_checkpoint_ = ckpts_->save(task_.model(), opt_, meta_);
    if (best) ckpts_->save_best(task_.model(), opt_, meta_);
  }
  dist_.barrier();
}

EvalCheckpointPolicy::Periodic EvalCheckpointPolicy::after_step(int64_t iter, bool stopping) {
  Periodic p;
  const bool epoch_end = iter % ipe_ == 0;
  const int64_t epochs_done = iter / ipe_;
  p.evaluated = epoch_end && cfg_.eval_interval > 0 && epochs_done % cfg_.eval_interval == 0;
  if (p.evaluated) p.best = evaluate(iter);
  const bool due =
      (epoch_end && epochs_done % cfg_.checkpoint.interval_epochs == 0) ||
      (cfg_.checkpoint.interval_iters > 0 && iter % cfg_.checkpoint.interval_iters == 0);
  if (!stopping && (due || p.best)) save(iter, p.best);
  return p;
}

void EvalCheckpointPolicy::at_stop(int64_t iter, StopReason reason, const Periodic& periodic) {
  // A run stopped by its time budget or max_iters is scored like a finished
  // one, so best-by-mAP also considers its last weights.
  const bool final_best = reason != StopReason::kSignal && cfg_.eval_interval > 0 &&
                          !periodic.evaluated && evaluate(iter);
  save(iter, final_best || periodic.best);
}

void EvalCheckpointPolicy::at_end(int64_t iter) { save(iter, evaluate(iter)); }

}  // namespace dtcl::train
