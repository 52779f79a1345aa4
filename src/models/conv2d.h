// torch::nn::Conv2d whose 3×3 layers follow this thread's convolution
// algorithm (ops/conv2d.h): inside a ConvAlgorithmScope of kWinograd by
// ops::conv2d where ops::conv_path is not kDirect, else exactly
// torch::nn::Conv2d's forward. Same options, parameters (weight, bias), initialisation and
// names, so checkpoints and the weight importers see no difference.
//
//   Conv2d c(torch::nn::Conv2dOptions(256, 256, 3).padding(1).bias(false));
//   auto y = c(x);
#pragma once

#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

namespace dtcl::models {

class Conv2dImpl : public torch::nn::Conv2dImpl {
 public:
  using torch::nn::Conv2dImpl::Conv2dImpl;
  torch::Tensor forward(const torch::Tensor& x);
};
TORCH_MODULE(Conv2d);

}  // namespace dtcl::models
