// ResNet-18/34/50 in torchvision's layout and parameter names, so that a
// torchvision `state_dict` (`conv1.weight`, `layer1.0.bn1.running_mean`,
// `layer2.0.downsample.0.weight`, ...) loads key for key
// (models/state_dict_io.h). The classifier (`fc`) is not built.
//
//   auto net = ResNet(ResNetOptions(50).frozen_stages(1).norm_eval(true));
//   std::vector<torch::Tensor> c = net->forward(images);   // [C5] by default
//   net->eval();
//   net->fold_batchnorm({});   // inference: every conv + BN as one conv
#pragma once

#include <torch/torch.h>

#include <vector>

#include "models/conv2d.h"
#include "models/fold_batchnorm.h"

namespace dtcl::models {

struct BackboneConfig;

/// The stem's 3x3 stride-2 max pooling (padding 1): torch::max_pool2d, bit
/// for bit in output and gradient, run in the memory layout whose CPU kernel
/// is faster; the result keeps the input's layout.
torch::Tensor stem_max_pool(const torch::Tensor& y);

struct ResNetOptions {
  explicit ResNetOptions(int depth = 50) : depth_(depth) {}
  /// The image backbone of `model.backbone`: only the stages up to the last
  /// of out_indices are built (later ones would be parameters no loss reaches).
  static ResNetOptions from(const BackboneConfig& backbone);
  /// 18 | 34 (BasicBlock) or 50 (Bottleneck). Fixed after construction.
  TORCH_ARG(int, depth);
  /// Width of the stem and of layer1 (64 in torchvision); stage k has
  /// base_width·2^k (·4 for Bottleneck outputs). Fixed after construction.
  TORCH_ARG(int, base_width) = 64;
  /// Input channels of the stem.
  TORCH_ARG(int, in_channels) = 3;
  /// Stages returned by forward (0 = layer1 … 3 = layer4), increasing.
  TORCH_ARG(std::vector<int>, out_indices) = std::vector<int>{3};
  /// -1: nothing frozen; 0: stem; k ≥ 1: stem and layer1..k (no gradients,
  /// kept in eval mode).
  TORCH_ARG(int, frozen_stages) = -1;
  /// BatchNorm layers always use running statistics and their affine
  /// parameters are frozen (mmdet's norm_eval + requires_grad=False).
  TORCH_ARG(bool, norm_eval) = false;
  /// Zero-initialise the last BN of each residual block.
  TORCH_ARG(bool, zero_init_residual) = false;
  /// Build the 3×3 stride-2 max-pool after the stem (torchvision: yes).
  TORCH_ARG(bool, with_maxpool) = true;
  /// Number of stages built (1..4); VPPSM's trunk uses 3.
  TORCH_ARG(int, num_stages) = 4;
  /// Without a snapshot fold (fold_batchnorm), every conv whose BatchNorm is
  /// frozen (eval mode, affine not trainable: frozen_batchnorm) runs as one
  /// convolution with the BN folded in, recomputed from the current weights
  /// in each forward so gradients reach the conv weight
  /// (models/fold_batchnorm.h, conv_bn_folded); with the stem's BN frozen
  /// the network runs channels-last on the CPU. With norm_eval (MapTR's
  /// frozen BN) that is the whole training forward; it equals the unfolded
  /// network to float rounding, values and gradients.
  TORCH_ARG(bool, fold_frozen_batchnorm) = false;
};

/// One residual block (BasicBlock when `bottleneck` is false). Parameter
/// names: conv1, bn1, conv2, bn2, [conv3, bn3], [downsample.0, downsample.1].
class ResNetBlockImpl : public torch::nn::Module {
 public:
  ResNetBlockImpl(int64_t in_ch, int64_t width, int64_t stride, bool bottleneck);
  torch::Tensor forward(const torch::Tensor& x);
  int64_t out_channels() const { return out_channels_; }
  /// The BN whose weight zero_init_residual zeroes.
  torch::nn::BatchNorm2d last_bn() const { return bottleneck_ ? bn3 : bn2; }
  /// Folds each conv + BN pair (models/fold_batchnorm.h); forward then runs
  /// the folded convs on inputs of options.dtype / memory format.
  void fold_batchnorm(const FoldOptions& options);
  void unfold_batchnorm() { folded_.clear(); }
  /// ResNetOptions::fold_frozen_batchnorm for this block's pairs (the frozen ones).
  void set_fold_frozen_batchnorm(bool on) { fold_frozen_ = on; }

  Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
  torch::nn::Sequential downsample{nullptr};

 private:
  /// conv_bn(i, x): pair i of (conv1, bn1), (conv2, bn2), [(conv3, bn3)],
  /// [downsample], folded or not.
  torch::Tensor conv_bn(size_t i, const torch::Tensor& x);

  bool bottleneck_;
  int64_t out_channels_;
  std::vector<std::pair<Conv2d, torch::nn::BatchNorm2d>> pairs_;
  std::vector<FoldedConv> folded_;  ///< one per pair once folded, else empty
  bool fold_frozen_ = false;        ///< fold frozen BNs in every forward
};
TORCH_MODULE(ResNetBlock);

class ResNetImpl : public torch::nn::Module {
 public:
  explicit ResNetImpl(const ResNetOptions& options);
  /// x: float [N, in_channels, H, W] → one tensor per out index,
  /// [N, C_k, H/s_k, W/s_k] with s_k = 4·2^k (2·2^k without max-pool).
  std::vector<torch::Tensor> forward(const torch::Tensor& x);
  /// Channels of stage k (0..num_stages-1).
  int64_t stage_channels(int k) const { return stage_channels_.at(k); }
  /// Channels of each output, in out_indices order.
  std::vector<int64_t> out_channels() const;
  /// Keeps frozen stages and (with norm_eval) every BN in eval mode;
  /// train(true) also drops the folded convs.
  void train(bool on = true) override;
  /// Inference path: every conv + BN becomes one folded conv (running
  /// statistics; the module must be in eval mode), run in options.dtype and
  /// memory format; forward casts its input to them and returns contiguous
  /// float32 outputs. A snapshot of the current weights: fold after loading
  /// weights and moving the module, again after changing them.
  void fold_batchnorm(const FoldOptions& options);
  void unfold_batchnorm();
  bool folded() const { return folded_stem_.weight().defined(); }
  const FoldOptions& fold_options() const { return fold_options_; }
  const ResNetOptions& options() const { return options_; }

  Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  std::vector<torch::nn::Sequential> layers;  ///< registered as layer1..layerN

 private:
  void freeze();
  ResNetOptions options_;
  FoldedConv folded_stem_;
  FoldOptions fold_options_;
  std::vector<int64_t> stage_channels_;
};
TORCH_MODULE(ResNet);

}  // namespace dtcl::models
