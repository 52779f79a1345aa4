// Global-norm gradient clipping and the non-finite loss guard.
//
//   double norm = clip_grad_global_norm(model.parameters(), 35.0);
//   NonFiniteGuard guard(cfg.train.nonfinite_patience);
//   if (!guard.check(iter, {{"loss_cls", 0.3}, {"loss_pts", NAN}})) continue;  // skip step
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dtcl::train {

/// Global L2 norm of all defined gradients of `params`, sqrt(Σ ||g||²).
double grad_global_norm(const std::vector<torch::Tensor>& params);

/// Scales every gradient by min(1, max_norm / (norm + 1e-6)) where norm is
/// the global L2 norm (torch.nn.utils.clip_grad_norm_ semantics). Returns the
/// norm before clipping. max_norm <= 0 disables clipping (norm still returned).
double clip_grad_global_norm(const std::vector<torch::Tensor>& params, double max_norm);

/// Counts consecutive steps with a non-finite loss term.
class NonFiniteGuard {
 public:
  explicit NonFiniteGuard(int patience) : patience_(patience) {}

  /// Returns true when every term is finite (the step may proceed). Otherwise
  /// warns "iteration <iter>: non-finite loss term <name> (<value>); step
  /// skipped (<n>/<K> in a row)" and returns false; the K-th such step in a
  /// row throws dtcl::Error(kRuntime, "train", "<K> non-finite steps in a
  /// row (last: <name>); stopping — lower the lr, enable clipping or check
  /// the data").
  bool check(int64_t iter, const std::vector<std::pair<std::string, double>>& terms);

  int consecutive() const { return consecutive_; }

 private:
  int patience_;
  int consecutive_ = 0;
};

}  // namespace dtcl::train
