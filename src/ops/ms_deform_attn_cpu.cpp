// Fast CPU kernel of multi-scale deformable attention, forward and backward.
//
// Forward parallelises over (batch, query, head): each task writes its own
// Dh-vector of the output. Backward parallelises over (batch, head) so every
// task owns the value-gradient slice grad_value[b, :, h, :] it scatters into —
// no atomics, no per-thread copies, deterministic results; the location and
// weight gradients of (b, q, h, l, p) are written by exactly one task.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <cmath>
#include <initializer_list>
#include <vector>

#include "ops/detail/kernels.h"
#include "ops/detail/vec.h"

namespace dtcl::ops::detail {
namespace {

/// One bilinear tap: the four corners of a sampling point with their
/// weights; a corner outside the map has valid = false.
template <typename scalar_t>
struct Bilinear {
  int64_t row[4];
  scalar_t w[4];
  scalar_t dwdx[4], dwdy[4];
  bool valid[4];
};

template <typename scalar_t>
inline Bilinear<scalar_t> bilinear(scalar_t x, scalar_t y, int64_t hl, int64_t wl) {
  // pixel = loc*W - 0.5, evaluated the way the reference gets there: ATen's
  // AVX2 grid_sample unnormalises g = 2·loc − 1 as fma(g + 1, W/2, −0.5).
  // At W = 200 one ulp of the pixel is 1.5e-5 px; matching the rounding took
  // the decoder benchmark's max|fast − reference| from 9e-6 to 3e-7.
  const scalar_t gx = x * scalar_t(2) - scalar_t(1), gy = y * scalar_t(2) - scalar_t(1);
  const scalar_t px =
      std::fma(gx + scalar_t(1), static_cast<scalar_t>(wl) / scalar_t(2), scalar_t(-0.5));
  const scalar_t py =
      std::fma(gy + scalar_t(1), static_cast<scalar_t>(hl) / scalar_t(2), scalar_t(-0.5));
  const scalar_t fx0 = std::floor(px), fy0 = std::floor(py);
  const scalar_t fx = px - fx0, fy = py - fy0;
  const int64_t x0 = static_cast<int64_t>(fx0), y0 = static_cast<int64_t>(fy0);
  Bilinear<scalar_t> b;
  const int64_t xs[4] = {x0, x0 + 1, x0, x0 + 1};
  const int64_t ys[4] = {y0, y0, y0 + 1, y0 + 1};
  b.w[0] = (1 - fy) * (1 - fx);
  b.w[1] = (1 - fy) * fx;
  b.w[2] = fy * (1 - fx);
  b.w[3] = fy * fx;
  b.dwdx[0] = -(1 - fy);
  b.dwdx[1] = (1 - fy);
  b.dwdx[2] = -fy;
  b.dwdx[3] = fy;
  b.dwdy[0] = -(1 - fx);
  b.dwdy[1] = -fx;
  b.dwdy[2] = (1 - fx);
  b.dwdy[3] = fx;
  for (int c = 0; c < 4; ++c) {
    b.valid[c] = xs[c] >= 0 && xs[c] < wl && ys[c] >= 0 && ys[c] < hl;
    b.row[c] = b.valid[c] ? ys[c] * wl + xs[c] : 0;
  }
  return b;
}

/// Points far outside the map (or NaN) would overflow the int64 cast; they
/// sample nothing, so they are skipped before the cast.
template <typename scalar_t>
inline bool in_reach(scalar_t x, scalar_t y) {
  return x > scalar_t(-1) && x < scalar_t(2) && y > scalar_t(-1) && y < scalar_t(2);
}

/// The bilinear taps of the L·P sampling points of one (b, q, h), computed
/// up front so that the corner rows of all of them can be prefetched before
/// the first is used (the rows are random accesses into a map of S rows).
template <typename scalar_t>
class QueryTaps {
 public:
  QueryTaps(const LevelLayout& lv, int64_t points, int64_t row_stride)
      : lv_(lv),
        P_(points),
        stride_(row_stride),
        taps_(static_cast<size_t>(lv.num_levels() * points)),
        live_(static_cast<size_t>(lv.num_levels() * points)) {}

  /// loc: the L·P (x, y) pairs of item i; skip[k]: the point is not sampled.
  /// Prefetches the Dh-vectors at base + level start + corner row, for each
  /// base in `bases` (value, and the value gradient in backward).
  template <typename Skip>
  void compute(const scalar_t* loc, const Skip& skip, std::initializer_list<const scalar_t*> bases,
               int64_t dh, bool write_last) {
    const int64_t L = lv_.num_levels();
    for (int64_t l = 0; l < L; ++l) {
      for (int64_t p = 0; p < P_; ++p) {
        const int64_t k = l * P_ + p;
        const scalar_t x = loc[2 * k], y = loc[2 * k + 1];
        live_[k] = !skip(k) && in_reach(x, y);
        if (!live_[k]) continue;
        taps_[k] = bilinear(x, y, lv_.height[l], lv_.width[l]);
        int b = 0;
        for (const scalar_t* base : bases) {
          const bool write = write_last && ++b == static_cast<int>(bases.size());
          for (int c = 0; c < 4; ++c) {
            if (!taps_[k].valid[c]) continue;
            prefetch_bytes(base + (lv_.start[l] + taps_[k].row[c]) * stride_,
                           dh * static_cast<int64_t>(sizeof(scalar_t)), write);
          }
        }
      }
    }
  }
  bool live(int64_t k) const { return live_[k] != 0; }
  const Bilinear<scalar_t>& operator[](int64_t k) const { return taps_[k]; }

 private:
  const LevelLayout& lv_;
  int64_t P_, stride_;
  std::vector<Bilinear<scalar_t>> taps_;
  std::vector<unsigned char> live_;
};

template <typename scalar_t>
void forward_kernel(const at::Tensor& value, const LevelLayout& lv, const at::Tensor& loc,
                    const at::Tensor& weights, at::Tensor& out) {
  const int64_t B = value.size(0), S = value.size(1), H = value.size(2), Dh = value.size(3);
  const int64_t Q = loc.size(1), L = loc.size(3), P = loc.size(4);
  const scalar_t* v = value.data_ptr<scalar_t>();
  const scalar_t* lp = loc.data_ptr<scalar_t>();
  const scalar_t* wp = weights.data_ptr<scalar_t>();
  scalar_t* op = out.data_ptr<scalar_t>();
  at::parallel_for(0, B * Q * H, 16, [&](int64_t begin, int64_t end) {
    QueryTaps<scalar_t> taps(lv, P, H * Dh);
    // The valid corners of one item as (weight, value row), in the order
    // (level, point, corner) that fixes the summation order.
    std::vector<scalar_t> coef(static_cast<size_t>(4 * L * P));
    std::vector<const scalar_t*> rows(coef.size());
    for (int64_t i = begin; i < end; ++i) {
      const int64_t h = i % H, b = i / (Q * H);
      const scalar_t* vb = v + b * S * H * Dh + h * Dh;
      const scalar_t* w = wp + i * L * P;
      taps.compute(
          lp + 2 * i * L * P, [&](int64_t k) { return w[k] == scalar_t(0); }, {vb}, Dh, false);
      int64_t n = 0;
      for (int64_t l = 0; l < L; ++l) {
        const scalar_t* vl = vb + lv.start[l] * H * Dh;
        for (int64_t p = 0; p < P; ++p) {
          const int64_t k = l * P + p;
          if (!taps.live(k)) continue;
          const Bilinear<scalar_t>& bl = taps[k];
          for (int c = 0; c < 4; ++c) {
            if (!bl.valid[c]) continue;
            coef[n] = w[k] * bl.w[c];
            rows[n++] = vl + bl.row[c] * H * Dh;
          }
        }
      }
      weighted_rows<scalar_t>(coef.data(), rows.data(), n, op + i * Dh, Dh);
    }
  });
}

template <typename scalar_t>
void backward_kernel(const at::Tensor& value, const LevelLayout& lv, const at::Tensor& loc,
                     const at::Tensor& weights, const at::Tensor& grad_out, at::Tensor& grad_value,
                     at::Tensor& grad_loc, at::Tensor& grad_weights) {
  const int64_t B = value.size(0), S = value.size(1), H = value.size(2), Dh = value.size(3);
  const int64_t Q = loc.size(1), L = loc.size(3), P = loc.size(4);
  const scalar_t* v = value.data_ptr<scalar_t>();
  const scalar_t* lp = loc.data_ptr<scalar_t>();
  const scalar_t* wp = weights.data_ptr<scalar_t>();
  const scalar_t* go = grad_out.data_ptr<scalar_t>();
  scalar_t* gv = grad_value.data_ptr<scalar_t>();
  scalar_t* gl = grad_loc.data_ptr<scalar_t>();
  scalar_t* gw = grad_weights.data_ptr<scalar_t>();
  at::parallel_for(0, B * H, 1, [&](int64_t begin, int64_t end) {
    QueryTaps<scalar_t> taps(lv, P, H * Dh);
    for (int64_t bh = begin; bh < end; ++bh) {
      const int64_t b = bh / H, h = bh % H;
      const int64_t base = b * S * H * Dh + h * Dh;
      for (int64_t q = 0; q < Q; ++q) {
        const int64_t i = (b * Q + q) * H + h;
        const scalar_t* g = go + i * Dh;
        taps.compute(
            lp + 2 * i * L * P, [](int64_t) { return false; }, {v + base, gv + base}, Dh, true);
        for (int64_t l = 0; l < L; ++l) {
          const scalar_t* vl = v + base + lv.start[l] * H * Dh;
          scalar_t* gvl = gv + base + lv.start[l] * H * Dh;
          const scalar_t wl = static_cast<scalar_t>(lv.width[l]);
          const scalar_t hl = static_cast<scalar_t>(lv.height[l]);
          for (int64_t p = 0; p < P; ++p) {
            const int64_t k = (i * L + l) * P + p;
            gw[k] = 0;
            gl[2 * k] = 0;
            gl[2 * k + 1] = 0;
            if (!taps.live(l * P + p)) continue;
            const scalar_t aw = wp[k];
            const Bilinear<scalar_t>& bl = taps[l * P + p];
            scalar_t gwk = 0, gpx = 0, gpy = 0;
            for (int c = 0; c < 4; ++c) {
              if (!bl.valid[c]) continue;
              const scalar_t* src = vl + bl.row[c] * H * Dh;
              scalar_t* dst = gvl + bl.row[c] * H * Dh;
              const scalar_t dg = dot<scalar_t>(g, src, Dh);
              axpy<scalar_t>(aw * bl.w[c], g, dst, Dh);
              gwk += bl.w[c] * dg;
              gpx += bl.dwdx[c] * dg;
              gpy += bl.dwdy[c] * dg;
            }
            gw[k] = gwk;
            gl[2 * k] = aw * gpx * wl;
            gl[2 * k + 1] = aw * gpy * hl;
          }
        }
      }
    }
  });
}

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

LevelLayout layout_from(AutogradContext* ctx) {
  LevelLayout lv;
  lv.height = ctx->saved_data["height"].toIntVector();
  lv.width = ctx->saved_data["width"].toIntVector();
  lv.start = ctx->saved_data["start"].toIntVector();
  return lv;
}

struct MsDeformAttnFunction : torch::autograd::Function<MsDeformAttnFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& value, const at::Tensor& loc,
                            const at::Tensor& weights, const LevelLayout& lv) {
    const at::Tensor v = value.contiguous(), l = loc.contiguous(), w = weights.contiguous();
    ctx->save_for_backward({v, l, w});
    ctx->saved_data["height"] = lv.height;
    ctx->saved_data["width"] = lv.width;
    ctx->saved_data["start"] = lv.start;
    at::Tensor out = at::empty({v.size(0), l.size(1), v.size(2) * v.size(3)}, v.options());
    AT_DISPATCH_FLOATING_TYPES(v.scalar_type(), "ms_deform_attn_fast_forward",
                               [&] { forward_kernel<scalar_t>(v, lv, l, w, out); });
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor& v = saved[0];
    const at::Tensor& l = saved[1];
    const at::Tensor& w = saved[2];
    const LevelLayout lv = layout_from(ctx);
    const at::Tensor g = grad_outputs[0].contiguous();
    at::Tensor gv = at::zeros_like(v);
    at::Tensor gl = at::empty_like(l);
    at::Tensor gw = at::empty_like(w);
    AT_DISPATCH_FLOATING_TYPES(v.scalar_type(), "ms_deform_attn_fast_backward",
                               [&] { backward_kernel<scalar_t>(v, lv, l, w, g, gv, gl, gw); });
    return {gv, gl, gw, at::Tensor()};
  }
};

}  // namespace

at::Tensor ms_deform_attn_fast(const at::Tensor& value, const LevelLayout& levels,
                               const at::Tensor& sampling_locations,
                               const at::Tensor& attention_weights) {
  RECORD_FUNCTION("dtcl::ms_deform_attn",
                  std::vector<c10::IValue>({value, sampling_locations, attention_weights}));
  return MsDeformAttnFunction::apply(value, sampling_locations, attention_weights, levels);
}

}  // namespace dtcl::ops::detail
