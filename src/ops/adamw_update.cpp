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
                "adamw_update: expected grad and moments of the parameter's shape ", param.sizes(),
                " and dtype ", param.scalar_type(), ", got ", t->sizes(), " ", t->scalar_type());
  }
  const double decay = 1 - s.lr * s.weight_decay;
  const double sqrt_bias2 = std::sqrt(1 - std::pow(s.beta2, static_cast<double>(s.step)));
  const double neg_step = -(s.lr / (1 - std::pow(s.beta1, static_cast<double>(s.step))));
  const bool layout_ok = fast_layout(param, grad, exp_avg, exp_avg_sq);
  const bool fast =
      impl == KernelImpl::kAuto ? layout_ok : use_fast_kernel(impl, param, "adamw_update");
  if (fast) {
    TORCH_CHECK(layout_ok, "adamw_update: the fast kernel takes contiguous float32 CPU tensors");
    // ATen rounds each double scalar to the tensor's float before its kernel.
    const auto f = [](double x) { return static_cast<float>(x); };
    detail::adamw_update_fast(param, grad, exp_avg, exp_avg_sq,
                              {f(decay), f(s.beta1), f(1 - s.beta1), f(s.beta2), f(1 - s.beta2),
                               f(sqrt_bias2), f(s.eps), f(neg_step)});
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
  if (s.weight_decay != 0) p.mul_(decay);
  m.mul_(s.beta1).add_(grad, 1 - s.beta1);
  v.mul_(s.beta2).addcmul_(grad, grad, 1 - s.beta2);
  const at::Tensor denom = (v.sqrt() / sqrt_bias2).add_(s.eps);
  p.addcdiv_(m, denom, neg_step);
}

}  // namespace dtcl::ops
