#include "ops/conv2d.h"

#include <ATen/ATen.h>

namespace dtcl::ops {
namespace {

thread_local ConvAlgorithm tls_algorithm = ConvAlgorithm::kDirect;

}  // namespace

const char* to_string(ConvAlgorithm algorithm) {
  switch (algorithm) {
    case ConvAlgorithm::kDirect: return "direct";
    case ConvAlgorithm::kWinograd: return "winograd";
  }
  return "unknown";
}

ConvAlgorithm conv_algorithm() { return tls_algorithm; }

ConvAlgorithmScope::ConvAlgorithmScope(ConvAlgorithm algorithm) : previous_(tls_algorithm) {
  tls_algorithm = algorithm;
}

ConvAlgorithmScope::~ConvAlgorithmScope() { tls_algorithm = previous_; }

namespace {

/// The rules both oneDNN paths share, for a 3×3 layer of this stride.
bool layer_applies(const at::Tensor& x, const at::Tensor& weight, at::IntArrayRef stride,
                   at::IntArrayRef padding, at::IntArrayRef dilation, int64_t groups,
                   int64_t want_stride) {
  if (!x.defined() || !weight.defined()) return false;
  if (!x.is_cpu() || !weight.is_cpu() || x.layout() != at::kStrided) return false;
  if (x.scalar_type() != at::kFloat || weight.scalar_type() != at::kFloat) return false;
  if (x.dim() != 4 || weight.dim() != 4 || groups != 1) return false;
  if (weight.size(2) != 3 || weight.size(3) != 3 || weight.size(1) != x.size(1)) return false;
  // oneDNN's AVX-512 Winograd kernels block both channel counts by 16.
  if (x.size(1) % 16 != 0 || weight.size(0) % 16 != 0) return false;
  const auto all = [](at::IntArrayRef v, int64_t lo, int64_t hi) {
    if (v.size() != 2) return false;
    for (int64_t e : v) {
      if (e < lo || e > hi) return false;
    }
    return true;
  };
  return all(stride, want_stride, want_stride) && all(dilation, 1, 1) && all(padding, 0, 1) &&
         x.size(2) + 2 * padding[0] >= 3 && x.size(3) + 2 * padding[1] >= 3;
}

bool float_bias(const at::Tensor& bias) {
  return !bias.defined() || bias.scalar_type() == at::kFloat;
}

}  // namespace

bool winograd_applies(const at::Tensor& x, const at::Tensor& weight, at::IntArrayRef stride,
                      at::IntArrayRef padding, at::IntArrayRef dilation, int64_t groups) {
  return layer_applies(x, weight, stride, padding, dilation, groups, 1);
}

bool blocked_weight_grad_applies(const at::Tensor& x, const at::Tensor& weight,
                                 at::IntArrayRef stride, at::IntArrayRef padding,
                                 at::IntArrayRef dilation, int64_t groups) {
  return layer_applies(x, weight, stride, padding, dilation, groups, 2);
}

at::Tensor conv2d_direct(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                         at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                         int64_t groups) {
  if (x.is_cpu() && at::hasMKLDNN()) {
    return at::mkldnn_convolution(x, weight, bias, padding, stride, dilation, groups);
  }
  return at::conv2d(x, weight, bias, stride, padding, dilation, groups);
}

ConvPath conv_path(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                   at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                   int64_t groups) {
  if (tls_algorithm != ConvAlgorithm::kWinograd || !float_bias(bias)) return ConvPath::kDirect;
  if (winograd_applies(x, weight, stride, padding, dilation, groups) &&
      winograd_available(x, weight, bias, padding)) {
    return ConvPath::kWinograd;
  }
  if (blocked_weight_grad_applies(x, weight, stride, padding, dilation, groups) &&
      blocked_weight_grad_available(x, weight, bias, stride, padding)) {
    return ConvPath::kBlockedWeightGrad;
  }
  return ConvPath::kDirect;
}

at::Tensor conv2d(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                  at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                  int64_t groups) {
  switch (conv_path(x, weight, bias, stride, padding, dilation, groups)) {
    case ConvPath::kWinograd: return conv2d_winograd(x, weight, bias, padding);
    case ConvPath::kBlockedWeightGrad:
      return conv2d_blocked_weight_grad(x, weight, bias, stride, padding);
    case ConvPath::kDirect: break;
  }
  return conv2d_direct(x, weight, bias, stride, padding, dilation, groups);
}

}  // namespace dtcl::ops
