#include "models/seg_head.h"

#include <torch/nn/functional/activation.h>

namespace dtcl::models {

namespace nn = torch::nn;

SegHeadImpl::SegHeadImpl(const SegHeadOptions& options) : options_(options) {
  const int64_t C = options.channels();
  conv1 = register_module("conv1", Conv2d(nn::Conv2dOptions(C, C, 3).padding(1).bias(false)));
  conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(C, options.classes(), 1)));
}

torch::Tensor SegHeadImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == options_.channels(), "SegHead: expected [B, ",
              options_.channels(), ", H, W], got ", x.sizes());
  return conv2(torch::relu(conv1(x)));
}

}  // namespace dtcl::models
