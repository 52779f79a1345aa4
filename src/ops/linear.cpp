#include <ATen/ATen.h>
#include <ATen/Config.h>

#include "ops/linear.h"

namespace dtcl::ops {
namespace {

bool fast_path_applies(const at::Tensor& x, const at::Tensor& weight) {
  if (!AT_MKLDNN_ENABLED() || !at::globalContext().userEnabledMkldnn()) return false;
  if (x.scalar_type() != at::kFloat || weight.scalar_type() != at::kFloat) return false;
  if (x.dim() < 1 || weight.dim() != 2) return false;
  const int64_t K = weight.size(1), O = weight.size(0);
  const int64_t M = K > 0 ? x.numel() / K : 0;
  return M >= kLinearFastMinRows && M * K * O >= kLinearFastMinMacs;
}

}  // namespace

at::Tensor linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                  KernelImpl impl) {
  if (!use_fast_kernel(impl, x, "ops::linear") || !fast_path_applies(x, weight))
    return at::linear(x, weight, bias);
  TORCH_CHECK(x.size(-1) == weight.size(1), "ops::linear: x has ", x.size(-1),
              " features, the weight expects ", weight.size(1));
  const int64_t K = weight.size(1), O = weight.size(0);
  const int64_t M = x.numel() / K;
  // Rows as the pixels of a 1 × M image with K channels, channels-last:
  // the same memory as the [M, K] matrix.
  const at::Tensor image = x.reshape({1, 1, M, K}).permute({0, 3, 1, 2});
  const at::Tensor y = at::convolution(image, weight.view({O, K, 1, 1}), bias, /*stride=*/{1, 1},
                                       /*padding=*/{0, 0}, /*dilation=*/{1, 1},
                                       /*transposed=*/false, /*output_padding=*/{0, 0},
                                       /*groups=*/1);
  std::vector<int64_t> out_shape(x.sizes().begin(), x.sizes().end());
  out_shape.back() = O;
  return y.permute({0, 2, 3, 1}).reshape(out_shape);
}

}  // namespace dtcl::ops
