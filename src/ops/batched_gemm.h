// Batched matrix products of small matrices, into a given output:
//
//   c[i] = beta · c[i] + op_a(a[i]) · op_b(b[i])     for every i of the batch
//
// where op(x) = xᵀ when its flag is set. libtorch's CPU bmm / baddbmm_ in this
// build (BLAS without MKL's batched GEMM) runs the batch one matrix after the
// other, each product threaded inside BLAS: for the decoder's attention tiles
// (160 matrices of 350 × 350 × 32) that costs 10–30× the arithmetic. The fast
// kernel hands whole matrices to the intra-op threads (at::parallel_for over
// the batch) and runs each product as one single-threaded BLAS sgemm; the
// reference is at::baddbmm_ (KernelImpl::kReference, and every dtype other
// than float32). Both sum in BLAS's order, so they agree to float rounding.
//
//   at::Tensor s = at::empty({160, 350, 350});
//   dtcl::ops::batched_gemm(s, q, false, k, true, 0.0);   // s = q · kᵀ
//   dtcl::ops::batched_gemm(o, s, false, v, false, 1.0);  // o += s · v
#pragma once

#include <ATen/core/Tensor.h>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// c [N, M, P] (written in place; may be a view whose rows are strided, e.g.
/// a narrow along dim 1, its last dim contiguous); a [N, M, K] (or [N, K, M]
/// with transpose_a), b [N, K, P] (or [N, P, K] with transpose_b); one dtype,
/// one device. beta = 0 ignores c's old values (NaN included), as BLAS does.
void batched_gemm(at::Tensor& c, const at::Tensor& a, bool transpose_a, const at::Tensor& b,
                  bool transpose_b, double beta, KernelImpl impl = KernelImpl::kAuto);

/// a · op(b) as a new [N, M, P] tensor (batched_gemm with beta 0).
at::Tensor batched_matmul(const at::Tensor& a, bool transpose_a, const at::Tensor& b,
                          bool transpose_b, KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
