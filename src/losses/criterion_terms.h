// The loss terms the Criterion is built from, one per `loss:` section. Each
// is made from its config section and reads only StepInputs; the Criterion
// decides which exist (make_loss_terms), never the presence of a tensor.
//
//   auto terms = losses::make_loss_terms(opt, &memory);
//   for (auto& t : terms) t->add(inputs, out);
#pragma once

#include <memory>
#include <vector>

#include "losses/loss_term_interface.h"

namespace dtcl::losses {

/// Detection first (its one-to-one matching feeds AIFCL), then one-to-many,
/// VPPSM, AIFCL, MCL, depth and MapTRv2's segmentation terms for the sections
/// that are enabled. `memory`
/// (the AIFCL negative bank) must outlive the terms.
std::vector<std::unique_ptr<LossTerm>> make_loss_terms(const CriterionOptions& opt,
                                                       AifclMemory* memory);

/// Targets of a frame normalised over the range, one per sample.
std::vector<NormalizedTargets> prepare_targets(const data::MapTargets& t, int64_t b_size,
                                               const Range2d& range);

}  // namespace dtcl::losses
