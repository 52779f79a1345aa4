#include "models/fold_batchnorm.h"

#include "models/autocast_scope.h"
#include "ops/conv2d.h"

namespace dtcl::models {
namespace {

/// The conv's numeric padding after the checks every fold makes.
c10::IntArrayRef checked_padding(const torch::nn::Conv2dImpl& conv,
                                 const torch::nn::BatchNorm2dImpl& bn) {
  const auto& geometry = conv.options;
  TORCH_CHECK(c10::holds_alternative<torch::enumtype::kZeros>(geometry.padding_mode()),
              "fold_conv_bn: expected a zero-padded conv");
  const auto* pad = c10::get_if<torch::ExpandingArray<2>>(&geometry.padding());
  TORCH_CHECK(pad != nullptr, "fold_conv_bn: expected numeric padding (not 'same' / 'valid')");
  TORCH_CHECK(bn.running_mean.defined() && bn.running_var.defined(),
              "fold_conv_bn: the BatchNorm has no running statistics");
  TORCH_CHECK(bn.options.num_features() == geometry.out_channels(), "fold_conv_bn: BatchNorm of ",
              bn.options.num_features(), " channels after a conv of ", geometry.out_channels());
  return c10::IntArrayRef(*pad);
}

}  // namespace

FoldedConv::FoldedConv(torch::Tensor weight, torch::Tensor bias, std::vector<int64_t> stride,
                       std::vector<int64_t> padding, std::vector<int64_t> dilation, int64_t groups)
    : weight_(std::move(weight)),
      bias_(std::move(bias)),
      stride_(std::move(stride)),
      padding_(std::move(padding)),
      dilation_(std::move(dilation)),
      groups_(groups) {}

torch::Tensor FoldedConv::forward(const torch::Tensor& x) const {
  TORCH_CHECK(weight_.defined(), "FoldedConv: forward of an empty (default-constructed) conv");
  return ops::conv2d(x, weight_, bias_, stride_, padding_, dilation_, groups_);
}

bool frozen_batchnorm(const torch::nn::BatchNorm2dImpl& bn) {
  if (bn.is_training()) return false;
  return !bn.options.affine() || !(bn.weight.requires_grad() || bn.bias.requires_grad());
}

torch::Tensor conv_bn_folded(const torch::nn::Conv2dImpl& conv,
                             const torch::nn::BatchNorm2dImpl& bn, const torch::Tensor& x) {
  const c10::IntArrayRef pad = checked_padding(conv, bn);
  const auto& geometry = conv.options;
  const int64_t out = geometry.out_channels();
  // The same float32 terms eval-mode batch_norm computes, per channel.
  auto scale = torch::rsqrt(bn.running_var + bn.options.eps());
  if (bn.options.affine()) scale = scale * bn.weight;
  auto bias = conv.bias.defined() ? conv.bias - bn.running_mean : -bn.running_mean;
  bias = bias * scale;
  if (bn.options.affine()) bias = bias + bn.bias;
  const auto format = x.is_contiguous(torch::MemoryFormat::ChannelsLast) && x.size(1) > 1
                          ? torch::MemoryFormat::ChannelsLast
                          : torch::MemoryFormat::Contiguous;
  // Under the CPU autocast (train.precision bf16) the convolution runs in
  // its dtype, as at::conv2d would: the input and the folded weight and bias
  // cast (differentiably: the fp32 weights get the gradient).
  const auto dtype = x.is_cpu() ? cpu_autocast_dtype_or(x.scalar_type()) : x.scalar_type();
  const auto weight = (conv.weight * scale.view({out, 1, 1, 1})).to(dtype).contiguous(format);
  return ops::conv2d(x.to(dtype), weight, bias.to(dtype), geometry.stride(), pad,
                     geometry.dilation(), geometry.groups());
}

FoldedConv fold_conv_bn(const torch::nn::Conv2dImpl& conv, const torch::nn::BatchNorm2dImpl& bn,
                        const FoldOptions& options) {
  const c10::IntArrayRef pad = checked_padding(conv, bn);
  const auto& geometry = conv.options;
  const int64_t out = geometry.out_channels();
  torch::NoGradGuard ng;
  const auto f64 = [](const torch::Tensor& t) { return t.detach().to(torch::kDouble); };
  auto scale = torch::rsqrt(f64(bn.running_var) + bn.options.eps());
  if (bn.options.affine()) scale = scale * f64(bn.weight);
  auto bias = conv.bias.defined() ? f64(conv.bias) : torch::zeros_like(scale);
  bias = (bias - f64(bn.running_mean)) * scale;
  if (bn.options.affine()) bias = bias + f64(bn.bias);
  auto weight = f64(conv.weight) * scale.view({out, 1, 1, 1});
  const auto format =
      options.channels_last ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
  return FoldedConv(weight.to(options.dtype).contiguous(format), bias.to(options.dtype),
                    c10::IntArrayRef(geometry.stride()).vec(), pad.vec(),
                    c10::IntArrayRef(geometry.dilation()).vec(), geometry.groups());
}

}  // namespace dtcl::models
