// Fast CPU kernel of GKT fixed-kernel sampling, forward and backward.
//
// Forward parallelises over (image, query, head); backward over (image, head)
// so each task owns grad_value[b, :, h, :] (no atomics, deterministic). The
// tap positions are recomputed in backward instead of stored: 15 roundings
// are cheaper than writing and re-reading B·Q·H·L·K int64 indices.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <cmath>

#include "ops/detail/kernels.h"
#include "ops/detail/vec.h"

namespace dtcl::ops::detail {
namespace {

/// clamp(round(a·n + offset), 0, n − 1) with the reference's arithmetic:
/// the product and the sum in scalar_t, round half to even.
template <typename scalar_t>
inline int64_t tap(scalar_t a, int64_t n, int64_t offset) {
  scalar_t pos = a * static_cast<scalar_t>(n) + static_cast<scalar_t>(offset);
  if (std::isnan(pos)) return 0;
  pos = std::min(std::max(pos, scalar_t(-1)), static_cast<scalar_t>(n));
  const int64_t i = static_cast<int64_t>(std::nearbyint(pos));
  return std::min(std::max<int64_t>(i, 0), n - 1);
}

struct Kernel {
  int64_t kh, kw;
};

/// Value-row (level-local s) of every tap of one anchor on one level.
template <typename scalar_t>
inline void tap_rows(scalar_t x, scalar_t y, int64_t hl, int64_t wl, Kernel k, int64_t* rows) {
  for (int64_t ky = 0; ky < k.kh; ++ky) {
    const int64_t r = tap(y, hl, ky - k.kh / 2);
    for (int64_t kx = 0; kx < k.kw; ++kx) rows[ky * k.kw + kx] = r * wl + tap(x, wl, kx - k.kw / 2);
  }
}

constexpr int64_t kMaxTaps = 255;

template <typename scalar_t>
void forward_kernel(const at::Tensor& value, const LevelLayout& lv, const at::Tensor& ref,
                    const at::Tensor& weights, Kernel k, at::Tensor& out) {
  const int64_t B = value.size(0), S = value.size(1), H = value.size(2), Dh = value.size(3);
  const int64_t Q = ref.size(1), L = lv.num_levels(), K = k.kh * k.kw;
  const scalar_t* v = value.data_ptr<scalar_t>();
  const scalar_t* rp = ref.data_ptr<scalar_t>();
  const scalar_t* wp = weights.data_ptr<scalar_t>();
  scalar_t* op = out.data_ptr<scalar_t>();
  at::parallel_for(0, B * Q * H, 16, [&](int64_t begin, int64_t end) {
    int64_t rows[kMaxTaps];
    for (int64_t i = begin; i < end; ++i) {
      const int64_t h = i % H, b = i / (Q * H);
      scalar_t* o = op + i * Dh;
      for (int64_t d = 0; d < Dh; ++d) o[d] = 0;
      for (int64_t l = 0; l < L; ++l) {
        tap_rows(rp[2 * i], rp[2 * i + 1], lv.height[l], lv.width[l], k, rows);
        const scalar_t* vl = v + ((b * S + lv.start[l]) * H + h) * Dh;
        const scalar_t* w = wp + (i * L + l) * K;
        for (int64_t t = 0; t < K; ++t) {
          const scalar_t wt = w[t];
          if (wt == scalar_t(0)) continue;
          axpy<scalar_t>(wt, vl + rows[t] * H * Dh, o, Dh);
        }
      }
    }
  });
}

template <typename scalar_t>
void backward_kernel(const at::Tensor& value, const LevelLayout& lv, const at::Tensor& ref,
                     const at::Tensor& weights, Kernel k, const at::Tensor& grad_out,
                     at::Tensor& grad_value, at::Tensor& grad_weights) {
  const int64_t B = value.size(0), S = value.size(1), H = value.size(2), Dh = value.size(3);
  const int64_t Q = ref.size(1), L = lv.num_levels(), K = k.kh * k.kw;
  const scalar_t* v = value.data_ptr<scalar_t>();
  const scalar_t* rp = ref.data_ptr<scalar_t>();
  const scalar_t* wp = weights.data_ptr<scalar_t>();
  const scalar_t* go = grad_out.data_ptr<scalar_t>();
  scalar_t* gv = grad_value.data_ptr<scalar_t>();
  scalar_t* gw = grad_weights.data_ptr<scalar_t>();
  at::parallel_for(0, B * H, 1, [&](int64_t begin, int64_t end) {
    int64_t rows[kMaxTaps];
    for (int64_t bh = begin; bh < end; ++bh) {
      const int64_t b = bh / H, h = bh % H;
      for (int64_t q = 0; q < Q; ++q) {
        const int64_t i = (b * Q + q) * H + h;
        const scalar_t* g = go + i * Dh;
        for (int64_t l = 0; l < L; ++l) {
          tap_rows(rp[2 * i], rp[2 * i + 1], lv.height[l], lv.width[l], k, rows);
          const int64_t base = ((b * S + lv.start[l]) * H + h) * Dh;
          const scalar_t* w = wp + (i * L + l) * K;
          scalar_t* gwl = gw + (i * L + l) * K;
          for (int64_t t = 0; t < K; ++t) {
            const scalar_t* src = v + base + rows[t] * H * Dh;
            scalar_t* dst = gv + base + rows[t] * H * Dh;
            gwl[t] = dot<scalar_t>(g, src, Dh);
            axpy<scalar_t>(w[t], g, dst, Dh);
          }
        }
      }
    }
  });
}

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

struct GktSampleFunction : torch::autograd::Function<GktSampleFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& value, const at::Tensor& ref,
                            const at::Tensor& weights, const LevelLayout& lv, int64_t kh,
                            int64_t kw) {
    const at::Tensor v = value.contiguous(), r = ref.contiguous(), w = weights.contiguous();
    ctx->save_for_backward({v, r, w});
    ctx->saved_data["height"] = lv.height;
    ctx->saved_data["width"] = lv.width;
    ctx->saved_data["start"] = lv.start;
    ctx->saved_data["kh"] = kh;
    ctx->saved_data["kw"] = kw;
    at::Tensor out = at::empty({v.size(0), r.size(1), v.size(2) * v.size(3)}, v.options());
    AT_DISPATCH_FLOATING_TYPES(v.scalar_type(), "gkt_sample_fast_forward", [&] {
      forward_kernel<scalar_t>(v, lv, r, w, {kh, kw}, out);
    });
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    LevelLayout lv;
    lv.height = ctx->saved_data["height"].toIntVector();
    lv.width = ctx->saved_data["width"].toIntVector();
    lv.start = ctx->saved_data["start"].toIntVector();
    const Kernel k{ctx->saved_data["kh"].toInt(), ctx->saved_data["kw"].toInt()};
    const at::Tensor g = grad_outputs[0].contiguous();
    at::Tensor gv = at::zeros_like(saved[0]);
    at::Tensor gw = at::empty_like(saved[2]);
    AT_DISPATCH_FLOATING_TYPES(saved[0].scalar_type(), "gkt_sample_fast_backward", [&] {
      backward_kernel<scalar_t>(saved[0], lv, saved[1], saved[2], k, g, gv, gw);
    });
    // Tap positions are piecewise constant in the anchors.
    return {gv, at::zeros_like(saved[1]), gw, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

at::Tensor gkt_sample_fast(const at::Tensor& value, const LevelLayout& levels,
                           const at::Tensor& reference_points, const at::Tensor& attention_weights,
                           int64_t kernel_h, int64_t kernel_w) {
  TORCH_CHECK(kernel_h * kernel_w <= kMaxTaps, "gkt_sample: expected at most ", kMaxTaps,
              " taps, got ", kernel_h * kernel_w);
  RECORD_FUNCTION("dtcl::gkt_sample",
                  std::vector<c10::IValue>({value, reference_points, attention_weights}));
  return GktSampleFunction::apply(value, reference_points, attention_weights, levels, kernel_h,
                                  kernel_w);
}

}  // namespace dtcl::ops::detail
