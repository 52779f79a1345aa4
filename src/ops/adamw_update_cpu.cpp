// AdamW update: the fast CPU kernel, one pass over (param, grad, m, v).
//
// Rounding follows ATen's vectorised kernels (adamw_update.h): the two
// moment updates are fused multiply-adds, every other operation rounds on
// its own. This file is compiled with -ffp-contract=off (src/CMakeLists.txt)
// so that the compiler adds no fusion of its own (p·(1 − lr·wd) + Δ would
// otherwise become one FMA where libtorch rounds twice). The loop exists in
// an AVX2+FMA version (std::fma inline, vectorised) and a baseline x86-64
// version (std::fma through libm: exact, slower), picked once at run time.
#include <ATen/Parallel.h>
#include <ATen/core/Tensor.h>

#include <cmath>
#include <cstdint>

#include "core/cpu_features.h"
#include "ops/detail/kernels.h"

namespace dtcl::ops::detail {
namespace {

// The element formula; `inline` so each loop below compiles it for its target.
inline __attribute__((always_inline)) void update_element(float& p, float g, float& m, float& v,
                                                          const AdamWScalars& s) {
  const float decayed = p * s.decay;
  const float m1 = std::fma(g, s.one_minus_beta1, m * s.beta1);
  const float v1 = std::fma(s.one_minus_beta2 * g, g, v * s.beta2);
  const float denom = std::sqrt(v1) / s.sqrt_bias2 + s.eps;
  p = decayed + s.neg_step * m1 / denom;
  m = m1;
  v = v1;
}

#if defined(__x86_64__)
__attribute__((target("avx2,fma"))) void update_range_avx2(float* __restrict__ p,
                                                           const float* __restrict__ g,
                                                           float* __restrict__ m,
                                                           float* __restrict__ v, int64_t n,
                                                           const AdamWScalars& s) {
  const AdamWScalars c = s;
  for (int64_t i = 0; i < n; ++i) update_element(p[i], g[i], m[i], v[i], c);
}
#endif

void update_range_baseline(float* __restrict__ p, const float* __restrict__ g,
                           float* __restrict__ m, float* __restrict__ v, int64_t n,
                           const AdamWScalars& s) {
  const AdamWScalars c = s;
  for (int64_t i = 0; i < n; ++i) update_element(p[i], g[i], m[i], v[i], c);
}

}  // namespace

void adamw_update_fast(const at::Tensor& param, const at::Tensor& grad, const at::Tensor& exp_avg,
                       const at::Tensor& exp_avg_sq, const AdamWScalars& s) {
  // Raw pointers write the parameter's storage directly; no autograd record.
  float* p = param.data_ptr<float>();
  const float* g = grad.data_ptr<float>();
  float* m = exp_avg.data_ptr<float>();
  float* v = exp_avg_sq.data_ptr<float>();
  const int64_t n = param.numel();
  at::parallel_for(0, n, int64_t{1} << 15, [&](int64_t begin, int64_t end) {
#if defined(__x86_64__)
    if (cpu_has_avx2_fma()) {
      update_range_avx2(p + begin, g + begin, m + begin, v + begin, end - begin, s);
      return;
    }
#endif
    update_range_baseline(p + begin, g + begin, m + begin, v + begin, end - begin, s);
  });
}

}  // namespace dtcl::ops::detail
