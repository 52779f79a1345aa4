// The model's fully connected layer: torch::nn::Linear's parameters,
// options and initialisation (so checkpoints and MapTR weight names are
// unchanged), with the forward through ops::linear — oneDNN for the large
// CPU projections, at::linear otherwise (ops/linear.h).
//
//   Linear value_proj = register_module("value_proj", Linear(256, 256));
//   torch::Tensor y = value_proj(x);  // x [..., 256] → [..., 256]
#pragma once

#include <torch/nn/modules/linear.h>

#include "ops/linear.h"

namespace dtcl::models {

class LinearImpl : public torch::nn::LinearImpl {
 public:
  using torch::nn::LinearImpl::LinearImpl;
  /// x [..., in_features] → [..., out_features].
  torch::Tensor forward(const torch::Tensor& x) { return ops::linear(x, weight, bias); }
};
TORCH_MODULE(Linear);

}  // namespace dtcl::models
