#include "train/step_runner.h"

#include <ATen/autocast_mode.h>

#include <cmath>

#include "core/error.h"
#include "core/stopwatch.h"

namespace dtcl::train {

StepRunner::StepRunner(TrainTask& task, Distributed& dist, const TrainConfig& cfg,
                       ShardLayout layout, const std::vector<ParamGroup>& groups,
                       torch::optim::Optimizer& opt, const LrSchedule& schedule)
    : task_(task), dist_(dist), cfg_(cfg), layout_(layout), groups_(groups), opt_(opt),
      schedule_(schedule), guard_(cfg.nonfinite_patience), loss_scale_(cfg.amp ? 512.0 : 1.0) {
  for (const auto& g : groups) params_.insert(params_.end(), g.params.begin(), g.params.end());
  if (cfg.amp) {
    DTCL_CHECK(!params_.empty() && params_.front().is_cuda(), ErrorKind::kConfig, "train.amp",
               "mixed precision needs a CUDA device; the model is on ",
               params_.empty() ? std::string("no parameters") : params_.front().device().str());
  }
}

void StepRunner::accumulate(int64_t iter, int64_t total, StepStats& s) {
  const int A = layout_.accumulate;
  const int rank = dist_.rank();
  for (int a = 0; a < A; ++a) {
    const BatchRequest request = layout_.request(iter, a, rank);
    const Stopwatch data_time;
    task_.load(request);
    s.data_seconds += data_time.seconds();
    if (a + 1 < A) {
      task_.prefetch(layout_.request(iter, a + 1, rank));
    } else if (iter + 1 < total) {
      task_.prefetch(layout_.request(iter + 1, 0, rank));
    }
    if (cfg_.amp) at::autocast::set_enabled(true);
    LossTerms lt = task_.forward_loss(dist_);
    if (cfg_.amp) {
      at::autocast::set_enabled(false);
      at::autocast::clear_cache();
    }
    DTCL_CHECK(lt.total.defined() && lt.total.numel() == 1, ErrorKind::kRuntime, "train",
               "the task's forward_loss must return a scalar total loss");
    const double tv = lt.total.item<double>();
    if (std::isfinite(tv)) (lt.total * (loss_scale_ / A)).backward();
    s.total += tv / A;
    if (s.term_names.empty()) {
      for (const auto& [name, t] : lt.terms) s.term_names.push_back(name);
      s.terms.assign(s.term_names.size(), 0.0);
    }
    for (size_t k = 0; k < lt.terms.size() && k < s.terms.size(); ++k) {
      s.terms[k] += lt.terms[k].second.detach().item<double>() / A;
    }
  }
}

void StepRunner::share(StepStats& s, const StopVotes& local) {
  std::vector<double> shared = s.terms;
  shared.push_back(s.total);
  shared.push_back(local.signal ? 1.0 : 0.0);
  shared.push_back(local.over_budget ? 1.0 : 0.0);
  shared = dist_.allreduce_sum(shared);
  const auto W = static_cast<double>(dist_.world_size());
  for (auto& v : shared) v /= W;
  const size_t k = s.terms.size();
  for (size_t i = 0; i < k; ++i) s.terms[i] = shared[i];
  s.total = shared[k];
  s.votes.signal = shared[k + 1] > 0;
  s.votes.over_budget = shared[k + 2] > 0;
}

StepStats StepRunner::run(int64_t iter, int64_t total, const StopPolicy& stop) {
  const Stopwatch step_time;
  StepStats s;
  opt_.zero_grad();
  accumulate(iter, total, s);
  dist_.allreduce_gradients(params_);
  if (loss_scale_ != 1.0) {
    torch::NoGradGuard ng;
    for (auto& p : params_) {
      if (p.grad().defined()) p.grad().div_(loss_scale_);
    }
  }
  s.grad_norm = clip_grad_global_norm(params_, cfg_.clip_grad_norm);
  share(s, stop.local_votes());

  std::vector<std::pair<std::string, double>> check;
  for (size_t k = 0; k < s.term_names.size(); ++k) check.emplace_back(s.term_names[k], s.terms[k]);
  check.emplace_back("total", s.total);
  check.emplace_back("grad_norm", s.grad_norm);
  s.stepped = guard_.check(iter, check);
  if (s.stepped) {
    set_group_lrs(opt_, groups_, schedule_.factor(iter));
    opt_.step();
  }
  s.seconds = step_time.seconds();
  return s;
}

}  // namespace dtcl::train
