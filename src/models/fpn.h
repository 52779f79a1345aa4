// FPN neck (mmdet layout): per input level a 1×1 lateral conv and a 3×3
// output conv, top-down nearest upsampling, no norm, no activation; extra
// outputs by stride-2 max-pool of the last one.
//
//   auto fpn = Fpn(FpnOptions({2048}, 256));        // DTCLMapper: one level
//   std::vector<torch::Tensor> feats = fpn->forward(resnet->forward(x));
#pragma once

#include <torch/torch.h>

#include <vector>

namespace dtcl::models {

struct FpnOptions {
  FpnOptions(std::vector<int64_t> in_channels, int64_t out_channels)
      : in_channels_(std::move(in_channels)), out_channels_(out_channels) {}
  /// Channels of each input level (from the backbone's out_channels()).
  TORCH_ARG(std::vector<int64_t>, in_channels);
  TORCH_ARG(int64_t, out_channels);
  /// Outputs; ≥ in_channels.size(); extra levels by max-pool. 0 = as inputs.
  TORCH_ARG(int, num_outs) = 0;
};

class FpnImpl : public torch::nn::Module {
 public:
  explicit FpnImpl(const FpnOptions& options);
  /// inputs[l]: float [N, in_channels[l], H_l, W_l] → [N, out_channels, H_l, W_l].
  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& inputs);
  int num_outs() const;

  torch::nn::ModuleList lateral_convs{nullptr}, fpn_convs{nullptr};

 private:
  FpnOptions options_;
};
TORCH_MODULE(Fpn);

}  // namespace dtcl::models
