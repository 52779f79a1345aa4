#include "losses/criterion.h"

#include <cmath>
#include <limits>

#include "losses/loss_terms.h"

namespace dtcl::losses {

void LossTerms::for_each(
    const std::function<void(const std::string&, const at::Tensor&)>& fn) const {
  auto emit = [&](const std::vector<DetectionTerms>& ls, const std::string& prefix) {
    for (size_t l = 0; l < ls.size(); ++l) {
      const std::string p = prefix + (l + 1 == ls.size() ? "" : "d" + std::to_string(l) + ".");
      if (ls[l].cls.defined()) fn(p + "loss_cls", ls[l].cls);
      if (ls[l].pts.defined()) fn(p + "loss_pts", ls[l].pts);
      if (ls[l].dir.defined()) fn(p + "loss_dir", ls[l].dir);
    }
  };
  emit(layers, "");
  emit(o2m_layers, "o2m.");
  if (ins_var.defined()) fn("loss_ins_var", ins_var);
  if (ins_dist.defined()) fn("loss_ins_dist", ins_dist);
  if (o2m_ins_var.defined()) fn("o2m.loss_ins_var", o2m_ins_var);
  if (o2m_ins_dist.defined()) fn("o2m.loss_ins_dist", o2m_ins_dist);
  if (vppsm_seg.defined()) fn("loss_vppsm_seg", vppsm_seg);
  if (cst.defined()) fn("loss_cst", cst);
  if (mo.defined()) fn("loss_mo", mo);
  if (depth.defined()) fn("loss_depth", depth);
  if (seg.defined()) fn("loss_seg", seg);
  if (pv_seg.defined()) fn("loss_pv_seg", pv_seg);
}

Criterion::Criterion(CriterionOptions opt)
    : opt_(std::make_unique<CriterionOptions>(std::move(opt))),
      memory_(std::make_unique<AifclMemory>()),
      terms_(make_loss_terms(*opt_, memory_.get())) {}

Criterion::~Criterion() = default;
Criterion::Criterion(Criterion&&) noexcept = default;
Criterion& Criterion::operator=(Criterion&&) noexcept = default;

std::vector<std::string> Criterion::sections() const {
  std::vector<std::string> out;
  for (const auto& t : terms_) out.emplace_back(t->section());
  return out;
}

LossTerms Criterion::operator()(const models::MapPredictions& pred,
                                const std::vector<models::MapPredictions>& history,
                                const data::Batch& batch) {
  const int64_t b_size = pred.cls_logits.defined() && pred.cls_logits.dim() == 4
                             ? pred.cls_logits.size(1) : 0;
  const auto gts = prepare_targets(batch.current.targets, b_size, opt_->range);
  const StepInputs in{pred, history, batch, gts};
  LossTerms out;
  for (auto& t : terms_) t->add(in, out);
  out.for_each([&](const std::string& name, const at::Tensor& v) {
    if (out.non_finite.empty() && !std::isfinite(v.detach().item<double>())) out.non_finite = name;
    out.total = out.total.defined() ? out.total + v : v;
  });
  if (!out.non_finite.empty()) {
    out.total = at::full({}, std::numeric_limits<float>::quiet_NaN(), pred.cls_logits.options());
  }
  return out;
}

}  // namespace dtcl::losses
