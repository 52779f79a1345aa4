// Linear layer y = x · Wᵀ + b for the model's large projections (BEV
// queries 20000 × 256, decoder points 1000 × 256) on CPU.
//
//   at::Tensor y = dtcl::ops::linear(x, weight, bias);  // x [..., K], weight [O, K] → [..., O]
//
// The fast kernel runs the product as a 1×1 convolution over the rows laid
// out channels-last ([1, K, 1, M] with K innermost — the memory of x as it
// is), which oneDNN computes about twice as fast as the BLAS sgemm behind
// at::linear on this machine (docs/kernels.md); forward and backward go
// through ATen's convolution, so autograd differentiates it as usual. It
// is taken for float32 CPU tensors of at least kLinearFastMinRows rows
// whose product has at least kLinearFastMinMacs multiply-adds (below that
// oneDNN's set-up costs more than it saves) when ATen has oneDNN; otherwise, and for the reference,
// at::linear runs. The two agree to float32 rounding (summation order).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// The smallest rows · in · out product the fast path takes (measured
/// break-even on 2 cores: ~1 M; 2 M leaves a margin), and the fewest rows
/// (below it ATen's convolution leaves oneDNN for its own slower path).
constexpr int64_t kLinearFastMinMacs = int64_t{1} << 21;
constexpr int64_t kLinearFastMinRows = 256;

/// x [..., K], weight [O, K], bias [O] or undefined → [..., O].
at::Tensor linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                  KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
