// AdamW update: checks, dispatch and the pure-ATen reference.
#include "ops/adamw_update.h"

#include <ATen/ATen.h>

#include <cmath>

#include "ops/detail/kernels.h"

namespace dtcl::ops {
namespace {

bool fast_layout(const at::Tensor& p, const at::Tensor& g, const at::Tensor& m,
                 const at::Tensor& v) {
  for (const at::Tensor* t : {&p, &g, &m, &v}) {
    if (t->scalar_type() != at::kFloat || !t->is_contiguous() || !t->device().is_cpu()) {
      return false;
    }
  }
  return true;
}

}  // namespace

void adamw_update(const at::Tensor& param, const at::Tensor& grad, const at::Tensor& exp_avg,
                  const at::Tensor& exp_avg_sq, const AdamWStep& s, KernelImpl impl) {
  TORCH_CHECK(s.step >= 1, "adamw_update: step counts from 1, got ", s.step);
  for (const at::Tensor* t : {&grad, &exp_avg, &exp_avg_sq}) {
    TORCH_CHECK(t->sizes() == param.sizes() && t->scalar_type() == param.scalar_type(),
                "adamw_update: expected grad and moments of the parameter's shape ",
                param.sizes(), " and dtype ", param.scalar_type(), ", got ", t->sizes(), " ",
                t->scalar_type());
  }
  const double bias1 = 1 - std::pow(s.beta1, static_cast<double>(s.step));
  const double bias2 = 1 - std::pow(s.beta2, static_cast<double>(s.step));
  const bool fast = impl == KernelImpl::kAuto ? fast_layout(param, grad, exp_avg, exp_avg_sq)
                                              : use_fast_kernel(impl, param, "adamw_update");
  if (fast) {
    TORCH_CHECK(fast_layout(param, grad, exp_avg, exp_avg_sq),
                "adamw_update: the fast kernel takes contiguous float32 CPU tensors");
    detail::adamw_update_fast(param, grad, exp_avg, exp_avg_sq,
                              {1 - s.lr * s.weight_decay, s.beta1, 1 - s.beta1, s.beta2,
                               1 - s.beta2, std::sqrt(bias2), s.eps, -(s.lr / bias1)});
    // The kernel writes through raw pointers; bump the version counters as
    // the in-place ATen ops would, so autograd still sees the writes.
    for (const at::Tensor* t : {&param, &exp_avg, &exp_avg_sq}) {
      t->unsafeGetTensorImpl()->bump_version();
    }
    return;
  }
  at::NoGradGuard no_grad;
  at::Tensor p = param;  // the in-place ops below write through these handles
  at::Tensor m = exp_avg;
  at::Tensor v = exp_avg_sq;
  if (s.weight_decay != 0) p.mul_(1 - s.lr * s.weight_decay);
  m.mul_(s.beta1).add_(grad, 1 - s.beta1);
  v.mul_(s.beta2).addcmul_(grad, grad, 1 - s.beta2);
  const at::Tensor denom = (v.sqrt() / std::sqrt(bias2)).add_(s.eps);
  p.addcdiv_(m, denom, -(s.lr / bias1));
}

}  // namespace dtcl::ops
