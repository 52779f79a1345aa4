// Frozen BatchNorm folded into the convolution before it, for inference
// (a snapshot, FoldedConv) and for training (conv_bn_folded, recomputed in
// every forward so that gradients reach the conv weight).
//
// In eval mode a BatchNorm2d is the per-channel affine map
//   y = (x − μ) · s + β,   s = γ / √(σ² + ε)
// of its running statistics, so conv → BN equals one convolution with
//   W' = W · s (per output channel),   b' = (b − μ) · s + β
// (b = 0 for a bias-free conv). FoldedConv holds W' and b' (in the dtype and
// memory format inference runs in) and applies them with one at::conv2d;
// ResNet::fold_batchnorm (models/resnet.h) swaps every conv + BN of the
// network for one. The folded copies are snapshots: fold after the weights
// are loaded and the model is on its device, and fold again after changing
// them (ResNet::train(true) drops them).
//
//   FoldedConv f = fold_conv_bn(*block->conv1, *block->bn1, {});
//   auto y = f.forward(x);   // == block->bn1(block->conv1(x)) in eval mode
#pragma once

#include <torch/torch.h>

namespace dtcl::models {

/// How a folded network runs.
struct FoldOptions {
  /// Weights (and the backbone's activations) in channels-last (NHWC) order.
  bool channels_last = false;
  /// Dtype of the folded weights and of the activations between them:
  /// float32, or bfloat16 for the reduced-precision inference mode.
  torch::ScalarType dtype = torch::kFloat;
};

/// One convolution with its BatchNorm folded in.
class FoldedConv {
 public:
  FoldedConv() = default;
  FoldedConv(torch::Tensor weight, torch::Tensor bias, std::vector<int64_t> stride,
             std::vector<int64_t> padding, std::vector<int64_t> dilation, int64_t groups);
  /// x [N, C_in, H, W] in the folded dtype → [N, C_out, H', W'].
  torch::Tensor forward(const torch::Tensor& x) const;
  const torch::Tensor& weight() const { return weight_; }
  const torch::Tensor& bias() const { return bias_; }

 private:
  torch::Tensor weight_, bias_;
  std::vector<int64_t> stride_, padding_, dilation_;
  int64_t groups_ = 1;
};

/// conv → bn (running statistics) as one convolution whose W' = W · s and
/// b' = (b − μ) · s + β are computed in this call from the modules' current
/// tensors, in float32 and inside the autograd graph: the gradient reaches
/// the conv weight (and a trainable BN's γ, β) as through the unfolded pair,
/// to float rounding. Training with a frozen BN (mmdet's norm_eval) runs its
/// backbone this way. x [N, C_in, H, W] float32 (channels-last runs oneDNN's
/// NHWC kernels; the weight follows x's layout) → [N, C_out, H', W'] in x's
/// layout. Same checks as fold_conv_bn.
torch::Tensor conv_bn_folded(const torch::nn::Conv2dImpl& conv,
                             const torch::nn::BatchNorm2dImpl& bn, const torch::Tensor& x);

/// True when `bn` is frozen: in eval mode (running statistics) with no
/// trainable affine parameters — the BNs conv_bn_folded stands in for.
bool frozen_batchnorm(const torch::nn::BatchNorm2dImpl& bn);

/// W' and b' of `conv` followed by `bn` with its running statistics (the
/// BN's training flag is not consulted: the caller folds only eval-mode
/// networks). Computed in float64, stored in options.dtype. Throws
/// c10::Error for a conv with non-zero padding mode or string padding, or a
/// BN without running statistics or of another width.
FoldedConv fold_conv_bn(const torch::nn::Conv2dImpl& conv, const torch::nn::BatchNorm2dImpl& bn,
                        const FoldOptions& options);

}  // namespace dtcl::models
