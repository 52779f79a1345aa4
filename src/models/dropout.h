// The model's dropout module: torch::nn::Dropout's behaviour (drop with
// probability p in training, identity in eval; no parameters or buffers, so
// checkpoints and state-dict names are unchanged) with the draws made by
// ops::apply_dropout — bit for bit libtorch's, in a fraction of the time
// (ops/bernoulli.h).
//
//   drop = register_module("drop", Dropout(0.1));
//   x = drop(x);
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "ops/bernoulli.h"

namespace dtcl::models {

class DropoutImpl : public torch::nn::Module {
 public:
  explicit DropoutImpl(double p = 0.5) : p_(p) {
    TORCH_CHECK(p >= 0 && p <= 1, "Dropout: expected p in [0, 1], got ", p);
  }
  at::Tensor forward(const at::Tensor& x) { return ops::apply_dropout(x, p_, is_training()); }
  double p() const { return p_; }

 private:
  double p_;
};
TORCH_MODULE(Dropout);

}  // namespace dtcl::models
