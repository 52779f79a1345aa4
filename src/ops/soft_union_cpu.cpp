// Fast CPU kernel of the soft union u = 1 − Π_n (1 − occ[n]).
//
// occ is [N, M] (M cells, contiguous). Both passes are parallel over cell
// ranges and walk the N maps in order, so every inner loop is contiguous.
// Backward: g_n = g · Π_{m<n} f_m · Π_{m>n} f_m with f = 1 − occ — the prefix
// product is written into the output row by row, then a descending pass
// multiplies in the suffix; no division, so zero factors are exact.
#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <vector>

#include "ops/detail/kernels.h"

namespace dtcl::ops::detail {
namespace {

constexpr int64_t kGrain = 4096;  // cells per task

template <typename scalar_t>
void forward_kernel(const scalar_t* occ, int64_t N, int64_t M, scalar_t* out) {
  at::parallel_for(0, M, kGrain, [&](int64_t c0, int64_t c1) {
    for (int64_t c = c0; c < c1; ++c) out[c] = 1;
    for (int64_t n = 0; n < N; ++n) {
      const scalar_t* o = occ + n * M;
      for (int64_t c = c0; c < c1; ++c) out[c] *= 1 - o[c];
    }
    for (int64_t c = c0; c < c1; ++c) out[c] = 1 - out[c];
  });
}

template <typename scalar_t>
void backward_kernel(const scalar_t* occ, const scalar_t* g, int64_t N, int64_t M, scalar_t* grad) {
  at::parallel_for(0, M, kGrain, [&](int64_t c0, int64_t c1) {
    std::vector<scalar_t> run(static_cast<size_t>(c1 - c0));
    // Prefix: grad[n] = g · Π_{m<n} f_m (∂u/∂occ[n] = +Π_{m≠n} f_m).
    for (int64_t c = c0; c < c1; ++c) run[c - c0] = g[c];
    for (int64_t n = 0; n < N; ++n) {
      const scalar_t* o = occ + n * M;
      scalar_t* gr = grad + n * M;
      for (int64_t c = c0; c < c1; ++c) {
        gr[c] = run[c - c0];
        run[c - c0] *= 1 - o[c];
      }
    }
    // Suffix: grad[n] *= Π_{m>n} f_m.
    for (int64_t c = c0; c < c1; ++c) run[c - c0] = 1;
    for (int64_t n = N - 1; n >= 0; --n) {
      const scalar_t* o = occ + n * M;
      scalar_t* gr = grad + n * M;
      for (int64_t c = c0; c < c1; ++c) {
        gr[c] *= run[c - c0];
        run[c - c0] *= 1 - o[c];
      }
    }
  });
}

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

struct SoftUnionFunction : torch::autograd::Function<SoftUnionFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& occ) {
    const at::Tensor o = occ.contiguous();
    ctx->save_for_backward({o});
    const int64_t N = o.size(0), M = o.numel() / N;
    at::Tensor out = at::empty(o.sizes().slice(1), o.options());
    AT_DISPATCH_FLOATING_TYPES(o.scalar_type(), "soft_union_fast_forward", [&] {
      forward_kernel<scalar_t>(o.data_ptr<scalar_t>(), N, M, out.data_ptr<scalar_t>());
    });
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const at::Tensor o = ctx->get_saved_variables()[0];
    const at::Tensor g = grad_outputs[0].contiguous();
    const int64_t N = o.size(0), M = o.numel() / N;
    at::Tensor grad = at::empty_like(o);
    AT_DISPATCH_FLOATING_TYPES(o.scalar_type(), "soft_union_fast_backward", [&] {
      backward_kernel<scalar_t>(o.data_ptr<scalar_t>(), g.data_ptr<scalar_t>(), N, M,
                                grad.data_ptr<scalar_t>());
    });
    return {grad};
  }
};

}  // namespace

at::Tensor soft_union_fast(const at::Tensor& occ) {
  RECORD_FUNCTION("dtcl::soft_union", std::vector<c10::IValue>({occ}));
  return SoftUnionFunction::apply(occ);
}

}  // namespace dtcl::ops::detail
