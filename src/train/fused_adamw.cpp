#include "train/fused_adamw.h"

#include <c10/util/string_utils.h>

#include <memory>
#include <string>
#include <tuple>

#include "ops/adamw_update.h"

namespace dtcl::train {
namespace {

using torch::optim::AdamWOptions;
using torch::optim::AdamWParamState;

bool any_amsgrad(const std::vector<torch::optim::OptimizerParamGroup>& groups) {
  for (const auto& g : groups) {
    if (static_cast<const AdamWOptions&>(g.options()).amsgrad()) return true;
  }
  return false;
}

}  // namespace

torch::Tensor FusedAdamW::step(LossClosure closure) {
  if (any_amsgrad(param_groups_)) return torch::optim::AdamW::step(std::move(closure));
  torch::NoGradGuard no_grad;
  torch::Tensor loss;
  if (closure) {
    torch::AutoGradMode enable_grad(true);
    loss = closure();
  }
  for (auto& group : param_groups_) {
    const auto& o = static_cast<const AdamWOptions&>(group.options());
    ops::AdamWStep s;
    s.lr = o.lr();
    std::tie(s.beta1, s.beta2) = o.betas();
    s.eps = o.eps();
    s.weight_decay = o.weight_decay();
    for (auto& p : group.params()) {
      const auto& grad = p.grad();
      if (!grad.defined()) continue;
      TORCH_CHECK(!grad.is_sparse(), "AdamW does not support sparse gradients");
      // The state key and its initialisation are libtorch's (AdamW::step).
      const std::string key = c10::guts::to_string(p.unsafeGetTensorImpl());
      auto it = state_.find(key);
      if (it == state_.end()) {
        auto st = std::make_unique<AdamWParamState>();
        st->step(0);
        st->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        st->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        it = state_.emplace(key, std::move(st)).first;
      }
      auto& st = static_cast<AdamWParamState&>(*it->second);
      st.step(st.step() + 1);
      s.step = st.step();
      ops::adamw_update(p, grad, st.exp_avg(), st.exp_avg_sq(), s);
    }
  }
  return loss;
}

}  // namespace dtcl::train
