#include "models/resnet.h"

#include <algorithm>

#include "models/model_config.h"

namespace dtcl::models {
namespace {

namespace nn = torch::nn;

Conv2d conv(int64_t in, int64_t out, int64_t k, int64_t stride, int64_t pad) {
  return Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(pad).bias(false));
}

}  // namespace

// The stem's pooling. It gives the same bits in either memory
// layout (a max is exact, both of ATen's CPU kernels scan the window in one
// order and keep the first maximum, and the backward adds a cell's
// gradients in the same output order), but the channels-last kernels are
// faster on a CPU: without autograd at every size measured (6x64x240x400:
// 35 vs 121 ms), with it up to 32 channels (12x16x64x96 forward + backward,
// dtcl_tiny_synth's stem: 2.1 vs 3.7 ms; at 64 channels 17 vs 15 ms). The
// result keeps the input's layout.
torch::Tensor stem_max_pool(const torch::Tensor& y) {
  const bool grad = torch::GradMode::is_enabled() && y.requires_grad();
  const bool channels_last_faster = !grad || y.size(1) <= 32;
  if (!y.device().is_cpu() || !channels_last_faster ||
      y.is_contiguous(torch::MemoryFormat::ChannelsLast)) {
    return torch::max_pool2d(y, /*kernel=*/3, /*stride=*/2, /*padding=*/1);
  }
  return torch::max_pool2d(y.contiguous(torch::MemoryFormat::ChannelsLast), 3, 2, 1).contiguous();
}

ResNetBlockImpl::ResNetBlockImpl(int64_t in_ch, int64_t width, int64_t stride, bool bottleneck)
    : bottleneck_(bottleneck), out_channels_(bottleneck ? width * 4 : width) {
  // torchvision ("pytorch" style): the stride sits on the 3×3 conv.
  if (bottleneck) {
    conv1 = register_module("conv1", conv(in_ch, width, 1, 1, 0));
    bn1 = register_module("bn1", nn::BatchNorm2d(width));
    conv2 = register_module("conv2", conv(width, width, 3, stride, 1));
    bn2 = register_module("bn2", nn::BatchNorm2d(width));
    conv3 = register_module("conv3", conv(width, out_channels_, 1, 1, 0));
    bn3 = register_module("bn3", nn::BatchNorm2d(out_channels_));
  } else {
    conv1 = register_module("conv1", conv(in_ch, width, 3, stride, 1));
    bn1 = register_module("bn1", nn::BatchNorm2d(width));
    conv2 = register_module("conv2", conv(width, width, 3, 1, 1));
    bn2 = register_module("bn2", nn::BatchNorm2d(width));
  }
  pairs_ = {{conv1, bn1}, {conv2, bn2}};
  if (bottleneck) pairs_.emplace_back(conv3, bn3);
  if (stride != 1 || in_ch != out_channels_) {
    Conv2d down_conv = conv(in_ch, out_channels_, 1, stride, 0);
    nn::BatchNorm2d down_bn(out_channels_);
    downsample = register_module("downsample", nn::Sequential(down_conv, down_bn));
    pairs_.emplace_back(down_conv, down_bn);
  }
}

void ResNetBlockImpl::fold_batchnorm(const FoldOptions& options) {
  folded_.clear();
  for (const auto& [c, bn] : pairs_) folded_.push_back(fold_conv_bn(*c, *bn, options));
}

torch::Tensor ResNetBlockImpl::conv_bn(size_t i, const torch::Tensor& x) {
  if (!folded_.empty()) return folded_[i].forward(x);
  auto& [c, bn] = pairs_[i];
  if (fold_frozen_ && frozen_batchnorm(*bn)) return conv_bn_folded(*c, *bn, x);
  return bn->forward(c->forward(x));
}

torch::Tensor ResNetBlockImpl::forward(const torch::Tensor& x) {
  // In-place ReLU / add on fresh tensors: autograd-safe (BN and conv
  // backward do not read their outputs) and one buffer less per block.
  auto y = conv_bn(0, x).relu_();
  if (bottleneck_) y = conv_bn(1, y).relu_();
  y = conv_bn(bottleneck_ ? 2 : 1, y);
  const auto identity = downsample ? conv_bn(pairs_.size() - 1, x) : x;
  // Folded float32 (no autograd): add and ReLU in one pass over the tensor.
  if (!folded_.empty() && y.scalar_type() == torch::kFloat) return at::_add_relu_(y, identity);
  return y.add_(identity).relu_();
}

ResNetImpl::ResNetImpl(const ResNetOptions& options) : options_(options) {
  const int depth = options.depth();
  TORCH_CHECK(depth == 18 || depth == 34 || depth == 50,
              "ResNet: expected depth 18, 34 or 50, got ", depth);
  TORCH_CHECK(options.num_stages() >= 1 && options.num_stages() <= 4,
              "ResNet: expected 1..4 stages, got ", options.num_stages());
  const bool bottleneck = depth == 50;
  const std::vector<int> blocks =
      depth == 18 ? std::vector<int>{2, 2, 2, 2} : std::vector<int>{3, 4, 6, 3};
  const int64_t w0 = options.base_width();
  conv1 = register_module("conv1", conv(options.in_channels(), w0, 7, 2, 3));
  bn1 = register_module("bn1", nn::BatchNorm2d(w0));
  int64_t in_ch = w0;
  for (int s = 0; s < options.num_stages(); ++s) {
    const int64_t width = w0 << s;
    nn::Sequential stage;
    for (int b = 0; b < blocks[s]; ++b) {
      ResNetBlock block(in_ch, width, (b == 0 && s > 0) ? 2 : 1, bottleneck);
      block->set_fold_frozen_batchnorm(options.fold_frozen_batchnorm());
      in_ch = block->out_channels();
      stage->push_back(block);
    }
    layers.push_back(register_module("layer" + std::to_string(s + 1), stage));
    stage_channels_.push_back(in_ch);
  }
  for (int i : options.out_indices()) {
    TORCH_CHECK(i >= 0 && i < options.num_stages(), "ResNet: out index ", i, " outside the ",
                options.num_stages(), " built stages");
  }
  // torchvision init: kaiming-normal (fan_out, relu) convs, BN weight 1 bias 0.
  for (auto& m : modules(/*include_self=*/false)) {
    if (auto* c = m->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(c->weight, 0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* bn = m->as<nn::BatchNorm2d>()) {
      nn::init::ones_(bn->weight);
      nn::init::zeros_(bn->bias);
    }
  }
  if (options.zero_init_residual()) {
    for (auto& m : modules(false)) {
      if (auto* blk = m->as<ResNetBlockImpl>()) nn::init::zeros_(blk->last_bn()->weight);
    }
  }
  freeze();
}

std::vector<int64_t> ResNetImpl::out_channels() const {
  std::vector<int64_t> out;
  for (int i : options_.out_indices()) out.push_back(stage_channels_.at(i));
  return out;
}

void ResNetImpl::freeze() {
  const int f = options_.frozen_stages();
  if (f >= 0) {
    for (auto& p : conv1->parameters()) p.set_requires_grad(false);
    for (auto& p : bn1->parameters()) p.set_requires_grad(false);
  }
  for (int s = 0; s < f && s < static_cast<int>(layers.size()); ++s) {
    for (auto& p : layers[s]->parameters()) p.set_requires_grad(false);
  }
  if (options_.norm_eval()) {
    for (auto& m : modules(false)) {
      if (auto* bn = m->as<nn::BatchNorm2d>()) {
        for (auto& p : bn->parameters()) p.set_requires_grad(false);
      }
    }
  }
}

void ResNetImpl::fold_batchnorm(const FoldOptions& options) {
  TORCH_CHECK(!is_training(), "ResNet::fold_batchnorm: expected eval mode (running statistics)");
  fold_options_ = options;
  folded_stem_ = fold_conv_bn(*conv1, *bn1, options);
  for (auto& stage : layers) {
    for (auto& m : stage->children()) m->as<ResNetBlockImpl>()->fold_batchnorm(options);
  }
}

void ResNetImpl::unfold_batchnorm() {
  folded_stem_ = FoldedConv();
  for (auto& stage : layers) {
    for (auto& m : stage->children()) m->as<ResNetBlockImpl>()->unfold_batchnorm();
  }
}

void ResNetImpl::train(bool on) {
  nn::Module::train(on);
  if (!on) return;
  unfold_batchnorm();
  const int f = options_.frozen_stages();
  if (f >= 0) {
    conv1->eval();
    bn1->eval();
  }
  for (int s = 0; s < f && s < static_cast<int>(layers.size()); ++s) layers[s]->eval();
  if (options_.norm_eval()) {
    for (auto& m : modules(false)) {
      if (auto* bn = m->as<nn::BatchNorm2d>()) bn->eval();
    }
  }
}

std::vector<torch::Tensor> ResNetImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == options_.in_channels(), "ResNet: expected [N, ",
              options_.in_channels(), ", H, W], got ", x.sizes());
  const bool fold = folded();
  // The per-forward fold of frozen BNs, channels-last from the stem on
  // (oneDNN's NHWC kernels, forward and backward, are the faster ones here).
  const bool fold_frozen = !fold && options_.fold_frozen_batchnorm() && frozen_batchnorm(*bn1);
  torch::Tensor y;
  if (fold) {
    y = x.to(fold_options_.dtype)
            .contiguous(fold_options_.channels_last ? torch::MemoryFormat::ChannelsLast
                                                    : torch::MemoryFormat::Contiguous);
    y = folded_stem_.forward(y).relu_();
  } else if (fold_frozen) {
    const auto format =
        x.is_cpu() ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
    y = conv_bn_folded(*conv1, *bn1, x.contiguous(format)).relu_();
  } else {
    y = torch::relu(bn1(conv1(x)));
  }
  if (options_.with_maxpool()) {
    y = stem_max_pool(y);
  }
  std::vector<torch::Tensor> out;
  size_t next = 0;
  const auto& idx = options_.out_indices();
  for (int s = 0; s < static_cast<int>(layers.size()) && next < idx.size(); ++s) {
    y = layers[s]->forward(y);
    if (idx[next] == s) {
      out.push_back(fold ? y.to(torch::kFloat).contiguous() : fold_frozen ? y.contiguous() : y);
      ++next;
    }
  }
  return out;
}

ResNetOptions ResNetOptions::from(const BackboneConfig& b) {
  const int stages = 1 + *std::max_element(b.out_indices.begin(), b.out_indices.end());
  return ResNetOptions(b.depth)
      .num_stages(stages)
      .base_width(b.base_width)
      .out_indices(b.out_indices)
      .frozen_stages(b.frozen_stages)
      .norm_eval(b.norm_eval)
      .fold_frozen_batchnorm(b.fold_frozen_batchnorm);
}

}  // namespace dtcl::models
