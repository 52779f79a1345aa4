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

bool winograd_applies(const at::Tensor& x, const at::Tensor& weight, at::IntArrayRef stride,
                      at::IntArrayRef padding, at::IntArrayRef dilation, int64_t groups) {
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
  return all(stride, 1, 1) && all(dilation, 1, 1) && all(padding, 0, 1) &&
         x.size(2) + 2 * padding[0] >= 3 && x.size(3) + 2 * padding[1] >= 3;
}

at::Tensor conv2d_direct(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                         at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                         int64_t groups) {
  if (x.is_cpu() && at::hasMKLDNN()) {
    return at::mkldnn_convolution(x, weight, bias, padding, stride, dilation, groups);
  }
  return at::conv2d(x, weight, bias, stride, padding, dilation, groups);
}

bool runs_winograd(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                   at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                   int64_t groups) {
  return tls_algorithm == ConvAlgorithm::kWinograd &&
         winograd_applies(x, weight, stride, padding, dilation, groups) &&
         (!bias.defined() || bias.scalar_type() == at::kFloat) &&
         winograd_available(x, weight, bias, padding);
}

at::Tensor conv2d(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                  at::IntArrayRef stride, at::IntArrayRef padding, at::IntArrayRef dilation,
                  int64_t groups) {
  if (runs_winograd(x, weight, bias, stride, padding, dilation, groups)) {
    return conv2d_winograd(x, weight, bias, padding);
  }
  return conv2d_direct(x, weight, bias, stride, padding, dilation, groups);
}

}  // namespace dtcl::ops
