// One AdamW update of a parameter tensor in place, element for element the
// formula of libtorch's torch::optim::AdamW (1.13):
//
//   p  ← p · (1 − lr·wd)                      (decoupled weight decay)
//   m  ← β1·m + (1 − β1)·g                    (first moment)
//   v  ← β2·v + (1 − β2)·g·g                  (second moment)
//   p  ← p − lr / (1 − β1^t) · m / (√v / √(1 − β2^t) + ε)
//
//   dtcl::ops::AdamWStep s{lr, beta1, beta2, eps, weight_decay, step};
//   dtcl::ops::adamw_update(p, p.grad(), exp_avg, exp_avg_sq, s);
//
// The reference is that ATen composition, op for op, so its rounding is
// libtorch's. The fast kernel does the same arithmetic in one pass over the
// four tensors instead of nine ATen calls (a few microseconds of dispatch
// each, which over the ~200 small tensors of a tiny model is most of the
// optimiser step). It rounds exactly as ATen's vectorised kernels do:
// `add_(g, α)` and `addcmul_(g, g, α)` are fused multiply-adds there, every
// other operation is one IEEE rounding — the tests compare it bitwise with
// torch::optim::AdamW.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// The scalars of one AdamW step; `step` counts from 1 (the bias corrections' t).
struct AdamWStep {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
  int64_t step = 1;
};

/// Updates `param`, `exp_avg` and `exp_avg_sq` in place from `grad`; all four
/// tensors have the same shape and dtype. The fast kernel takes contiguous
/// float32 CPU tensors; kAuto falls back to the reference for anything else.
void adamw_update(const at::Tensor& param, const at::Tensor& grad, const at::Tensor& exp_avg,
                  const at::Tensor& exp_avg_sq, const AdamWStep& s,
                  KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
