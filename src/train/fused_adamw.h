// FusedAdamW: torch::optim::AdamW whose step updates each parameter in one
// pass (ops::adamw_update) instead of nine ATen calls.
//
//   auto opt = std::make_unique<dtcl::train::FusedAdamW>(groups, defaults);
//   opt->step();   // the same numbers as torch::optim::AdamW::step, bit for bit
//
// It is an AdamW: the options, the per-parameter state (AdamWParamState:
// step, exp_avg, exp_avg_sq, keyed as libtorch keys it) and save / load are
// the base class's, so checkpoints read and write the same archive. A
// parameter whose tensors are not contiguous float32 on the CPU takes the
// ATen composition; a group with amsgrad takes the base class's step.
#pragma once

#include <torch/optim/adamw.h>

#include <vector>

namespace dtcl::train {

class FusedAdamW : public torch::optim::AdamW {
 public:
  using torch::optim::AdamW::AdamW;
  torch::Tensor step(LossClosure closure = nullptr) override;
};

}  // namespace dtcl::train
