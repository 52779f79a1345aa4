#include "train/step_runner.h"

#include "core/error.h"
#include "core/stopwatch.h"
#include "models/autocast_scope.h"

namespace dtcl::train {

StepRunner::StepRunner(TrainTask& task, Distributed& dist, const TrainConfig& cfg,
                       ShardLayout layout, const std::vector<ParamGroup>& groups,
                       torch::optim::Optimizer& opt, const LrSchedule& schedule)
    : task_(task),
      dist_(dist),
      cfg_(cfg),
      layout_(layout),
      groups_(groups),
      opt_(opt),
      schedule_(schedule),
      guard_(cfg.nonfinite_patience),
      loss_scale_(cfg.amp ? 512.0 : 1.0) {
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
  // Every micro-batch is loaded before the first forward: the losses are
  // normalised by counts of the whole step (MapTR divides by the positives
  // of its whole batch), and the counts come from the targets alone.
  task_.begin_step();
  StepCounts counts;
  counts.world_size = dist_.world_size();
  for (int a = 0; a < A; ++a) {
    const Stopwatch data_time;
    const std::vector<double> c = task_.load(layout_.request(iter, a, rank));
    s.data_seconds += data_time.seconds();
    if (a + 1 < A) {
      task_.prefetch(layout_.request(iter, a + 1, rank));
    } else if (iter + 1 < total) {
      task_.prefetch(layout_.request(iter + 1, 0, rank));
    }
    if (a == 0) counts.local.assign(c.size(), 0.0);
    DTCL_CHECK(c.size() == counts.local.size(), ErrorKind::kRuntime, "train",
               "the task's load returned ", c.size(), " counts, earlier ", counts.local.size());
    for (size_t k = 0; k < c.size(); ++k) counts.local[k] += c[k];
  }
  counts.global = counts.world_size > 1 && !counts.local.empty() ? dist_.allreduce_sum(counts.local)
                                                                 : counts.local;
  // The terms stay tensors until the step's end: one read for all of them.
  std::vector<torch::Tensor> sums;
  torch::Tensor total_sum;
  for (int a = 0; a < A; ++a) {
    // backbone_neck: the task's model autocasts only those (MapTask sets
    // ForwardOptions::autocast_backbone); forward: all of it, loss included
    // (train.amp is CUDA's mixed precision).
    const bool whole = cfg_.amp && cfg_.amp_scope == AmpScope::kForward;
    LossTerms lt;
    {
      const models::AutocastScope amp(c10::Device(c10::kCUDA), whole);
      lt = task_.forward_loss(static_cast<size_t>(a), counts);
    }
    DTCL_CHECK(lt.total.defined() && lt.total.numel() == 1, ErrorKind::kRuntime, "train",
               "the task's forward_loss must return a scalar total loss");
    // A non-finite loss back-propagates NaN gradients; the guard below sees
    // the term and the gradient norm and skips the step.
    (lt.total * loss_scale_).backward();
    const auto t = lt.total.detach().to(torch::kDouble);
    total_sum = total_sum.defined() ? total_sum + t : t;
    if (a == 0) {
      for (const auto& [name, v] : lt.terms) s.term_names.push_back(name);
      sums.assign(s.term_names.size(), torch::Tensor());
    }
    DTCL_CHECK(lt.terms.size() == sums.size(), ErrorKind::kRuntime, "train", "micro-batch ", a,
               " logged ", lt.terms.size(), " terms, the first ", sums.size());
    for (size_t k = 0; k < sums.size(); ++k) {
      const auto v = lt.terms[k].second.detach().to(torch::kDouble).reshape({});
      sums[k] = sums[k].defined() ? sums[k] + v : v;
    }
  }
  sums.push_back(total_sum.reshape({}));
  const auto host = torch::stack(sums).to(torch::kCPU).contiguous();
  const double* h = host.data_ptr<double>();
  s.terms.assign(h, h + s.term_names.size());
  s.total = h[s.term_names.size()];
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
  task_.after_backward();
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
