#include "models/conv2d.h"

#include "ops/conv2d.h"

namespace dtcl::models {

torch::Tensor Conv2dImpl::forward(const torch::Tensor& x) {
  const auto* pad = c10::get_if<torch::ExpandingArray<2>>(&options.padding());
  if (pad != nullptr && c10::holds_alternative<torch::enumtype::kZeros>(options.padding_mode()) &&
      ops::conv_path(x, weight, bias, options.stride(), *pad, options.dilation(),
                     options.groups()) != ops::ConvPath::kDirect) {
    return ops::conv2d(x, weight, bias, options.stride(), *pad, options.dilation(),
                       options.groups());
  }
  return torch::nn::Conv2dImpl::forward(x);
}

}  // namespace dtcl::models
