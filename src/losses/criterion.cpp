#include "losses/criterion.h"

#include <algorithm>

#include "core/error.h"
#include "losses/criterion_terms.h"

namespace dtcl::losses {

NormaliserCounts NormaliserCounts::from_vector(const std::vector<double>& v) {
  DTCL_CHECK(v.size() == 3, ErrorKind::kRuntime, "train",
             "expected 3 normaliser counts (num_pos, num_pos_o2m, samples), got ", v.size());
  return NormaliserCounts{v[0], v[1], v[2]};
}

StepNormalisers StepNormalisers::of_step(const NormaliserCounts& local,
                                         const NormaliserCounts& global, int world_size) {
  const double w = std::max(1, world_size);
  StepNormalisers n;
  n.num_pos = std::max(global.num_pos / w, 1.0);
  n.num_pos_o2m = std::max(global.num_pos_o2m / w, 1.0);
  n.samples = std::max(local.samples, 1.0);
  return n;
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

NormaliserCounts Criterion::count(const data::Batch& batch) const {
  // A complete min-cost assignment of Q queries to G instances matches
  // min(Q, G) pairs, whatever the predictions: the count needs no forward.
  NormaliserCounts c;
  const auto& labels = batch.current.targets.labels;
  c.samples = static_cast<double>(batch.batch_size() > 0 ? batch.batch_size()
                                                         : static_cast<int64_t>(labels.size()));
  const int64_t repeats = opt_->loss.one2many.enabled ? opt_->loss.one2many.repeats : 0;
  for (const auto& l : labels) {
    const int64_t g = l.defined() ? l.size(0) : 0;
    c.num_pos += static_cast<double>(std::min(opt_->num_queries, g));
    if (repeats > 0)
      c.num_pos_o2m += static_cast<double>(std::min(opt_->num_queries_o2m, repeats * g));
  }
  return c;
}

CriterionOutput Criterion::operator()(const models::MapPredictions& pred,
                                      const std::vector<models::MapPredictions>& history,
                                      const data::Batch& batch, const StepNormalisers& norm) {
  const int64_t b_size =
      pred.cls_logits.defined() && pred.cls_logits.dim() == 4 ? pred.cls_logits.size(1) : 0;
  CriterionOutput out;
  out.gts = prepare_targets(batch.current.targets, b_size, opt_->range);
  out.norm = norm;
  StepInputs in{pred, history, batch, out.gts, norm};
  in.sample_weight = static_cast<double>(b_size) / norm.samples;
  in.record = recording_;
  for (auto& t : terms_) t->add(in, out);
  return out;
}

CriterionOutput Criterion::operator()(const models::MapPredictions& pred,
                                      const std::vector<models::MapPredictions>& history,
                                      const data::Batch& batch) {
  return (*this)(pred, history, batch, StepNormalisers::of_batch(count(batch)));
}

}  // namespace dtcl::losses
