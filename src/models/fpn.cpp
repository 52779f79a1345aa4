#include "models/fpn.h"

#include "models/conv2d.h"

namespace dtcl::models {

namespace nn = torch::nn;

FpnImpl::FpnImpl(const FpnOptions& options) : options_(options) {
  TORCH_CHECK(!options.in_channels().empty(), "Fpn: expected at least one input level");
  TORCH_CHECK(options.num_outs() == 0 ||
                  options.num_outs() >= static_cast<int>(options.in_channels().size()),
              "Fpn: num_outs must be >= the input levels, got ", options.num_outs());
  lateral_convs = register_module("lateral_convs", nn::ModuleList());
  fpn_convs = register_module("fpn_convs", nn::ModuleList());
  for (int64_t c : options.in_channels()) {
    nn::Conv2d lat(nn::Conv2dOptions(c, options.out_channels(), 1));
    Conv2d out(nn::Conv2dOptions(options.out_channels(), options.out_channels(), 3).padding(1));
    // mmdet ConvModule default init: xavier-uniform weights, zero bias.
    for (nn::Conv2dImpl* conv : {lat.get(), static_cast<nn::Conv2dImpl*>(out.get())}) {
      nn::init::xavier_uniform_(conv->weight);
      nn::init::zeros_(conv->bias);
    }
    lateral_convs->push_back(lat);
    fpn_convs->push_back(out);
  }
}

int FpnImpl::num_outs() const {
  return options_.num_outs() == 0 ? static_cast<int>(options_.in_channels().size())
                                  : options_.num_outs();
}

std::vector<torch::Tensor> FpnImpl::forward(const std::vector<torch::Tensor>& inputs) {
  const size_t n = options_.in_channels().size();
  TORCH_CHECK(inputs.size() == n, "Fpn: expected ", n, " levels, got ", inputs.size());
  std::vector<torch::Tensor> lat(n);
  for (size_t i = 0; i < n; ++i) {
    lat[i] = lateral_convs[i]->as<nn::Conv2d>()->forward(inputs[i]);
  }
  for (size_t i = n - 1; i > 0; --i) {
    lat[i - 1] =
        lat[i - 1] + torch::upsample_nearest2d(lat[i], {lat[i - 1].size(2), lat[i - 1].size(3)});
  }
  std::vector<torch::Tensor> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = fpn_convs[i]->as<Conv2d>()->forward(lat[i]);
  for (int i = static_cast<int>(n); i < num_outs(); ++i) {
    out.push_back(torch::max_pool2d(out.back(), 1, 2));
  }
  return out;
}

}  // namespace dtcl::models
