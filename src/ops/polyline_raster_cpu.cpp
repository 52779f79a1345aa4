// Fast CPU kernel of the polyline soft rasteriser, forward and backward.
//
// Parallel over polylines; each task keeps a per-pixel (nearest distance²,
// segment, t) table for its polyline and visits, per segment, only the pixels
// of the segment's bounding box grown by R — a pixel farther than R from
// every segment has occupancy 0 and no gradient. Segments are visited in
// order with a strict "<", so ties go to the first segment as in the
// reference's argmin. Backward recomputes the table (cheaper than storing
// N·H·W of it) and owns its polyline's point gradients, so no atomics.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "ops/detail/kernels.h"

namespace dtcl::ops::detail {
namespace {

struct Canvas {
  int64_t height, width;
  double sigma, radius;
};

/// Per-pixel nearest segment of one polyline, for pixels within R.
template <typename scalar_t>
struct NearestTable {
  std::vector<scalar_t> d2, t;
  std::vector<int32_t> seg;  ///< −1: no segment within R

  void compute(const scalar_t* pts, int64_t P, const Canvas& c) {
    const int64_t H = c.height, W = c.width;
    d2.assign(H * W, std::numeric_limits<scalar_t>::infinity());
    t.assign(H * W, 0);
    seg.assign(H * W, -1);
    const double R = c.radius;
    for (int64_t s = 0; s + 1 < P; ++s) {
      const scalar_t ax = pts[2 * s], ay = pts[2 * s + 1];
      const scalar_t bx = pts[2 * s + 2], by = pts[2 * s + 3];
      if (!std::isfinite(ax) || !std::isfinite(ay) || !std::isfinite(bx) || !std::isfinite(by)) {
        continue;
      }
      // Pixel centre j + 0.5 within [min − R, max + R].
      const auto lo = [](double v, int64_t n) {
        return std::clamp<double>(std::ceil(v - 0.5), 0.0, static_cast<double>(n));
      };
      const auto hi = [](double v, int64_t n) {
        return std::clamp<double>(std::floor(v - 0.5), -1.0, static_cast<double>(n - 1));
      };
      const int64_t j0 = static_cast<int64_t>(lo(std::min<double>(ax, bx) - R, W));
      const int64_t j1 = static_cast<int64_t>(hi(std::max<double>(ax, bx) + R, W));
      const int64_t i0 = static_cast<int64_t>(lo(std::min<double>(ay, by) - R, H));
      const int64_t i1 = static_cast<int64_t>(hi(std::max<double>(ay, by) + R, H));
      const scalar_t abx = bx - ax, aby = by - ay;
      const scalar_t len2 = abx * abx + aby * aby;
      const scalar_t denom = len2 > 0 ? len2 : scalar_t(1);
      for (int64_t i = i0; i <= i1; ++i) {
        const scalar_t py = static_cast<scalar_t>(i) + scalar_t(0.5);
        const scalar_t apy = py - ay;
        for (int64_t j = j0; j <= j1; ++j) {
          const scalar_t px = static_cast<scalar_t>(j) + scalar_t(0.5);
          const scalar_t apx = px - ax;
          scalar_t tt = (apx * abx + apy * aby) / denom;
          tt = std::min(std::max(tt, scalar_t(0)), scalar_t(1));
          const scalar_t dx = apx - tt * abx, dy = apy - tt * aby;
          const scalar_t dd = dx * dx + dy * dy;
          const int64_t k = i * W + j;
          if (dd < d2[k]) {
            d2[k] = dd;
            t[k] = tt;
            seg[k] = static_cast<int32_t>(s);
          }
        }
      }
    }
  }
};

template <typename scalar_t>
void forward_kernel(const at::Tensor& pts, const at::Tensor& w, const Canvas& c, at::Tensor& out) {
  const int64_t N = pts.size(0), P = pts.size(1), HW = c.height * c.width;
  const scalar_t* pp = pts.data_ptr<scalar_t>();
  const scalar_t* wp = w.data_ptr<scalar_t>();
  scalar_t* op = out.data_ptr<scalar_t>();
  const scalar_t r2 = static_cast<scalar_t>(c.radius * c.radius);
  const scalar_t k = static_cast<scalar_t>(-0.5 / (c.sigma * c.sigma));
  at::parallel_for(0, N, 1, [&](int64_t begin, int64_t end) {
    NearestTable<scalar_t> table;
    for (int64_t n = begin; n < end; ++n) {
      table.compute(pp + n * P * 2, P, c);
      scalar_t* o = op + n * HW;
      for (int64_t q = 0; q < HW; ++q) {
        o[q] = (table.seg[q] >= 0 && table.d2[q] <= r2) ? wp[n] * std::exp(table.d2[q] * k)
                                                        : scalar_t(0);
      }
    }
  });
}

template <typename scalar_t>
void backward_kernel(const at::Tensor& pts, const at::Tensor& w, const Canvas& c,
                     const at::Tensor& grad_out, at::Tensor& grad_pts, at::Tensor& grad_w) {
  const int64_t N = pts.size(0), P = pts.size(1), H = c.height, W = c.width;
  const scalar_t* pp = pts.data_ptr<scalar_t>();
  const scalar_t* wp = w.data_ptr<scalar_t>();
  const scalar_t* gp = grad_out.data_ptr<scalar_t>();
  scalar_t* gpts = grad_pts.data_ptr<scalar_t>();
  scalar_t* gw = grad_w.data_ptr<scalar_t>();
  const scalar_t r2 = static_cast<scalar_t>(c.radius * c.radius);
  const scalar_t k = static_cast<scalar_t>(-0.5 / (c.sigma * c.sigma));
  at::parallel_for(0, N, 1, [&](int64_t begin, int64_t end) {
    NearestTable<scalar_t> table;
    for (int64_t n = begin; n < end; ++n) {
      const scalar_t* p = pp + n * P * 2;
      table.compute(p, P, c);
      const scalar_t* g = gp + n * H * W;
      scalar_t* gq = gpts + n * P * 2;
      for (int64_t q = 0; q < P * 2; ++q) gq[q] = 0;
      scalar_t gwn = 0;
      for (int64_t i = 0; i < H; ++i) {
        for (int64_t j = 0; j < W; ++j) {
          const int64_t q = i * W + j;
          const int32_t s = table.seg[q];
          if (s < 0 || table.d2[q] > r2 || g[q] == scalar_t(0)) continue;
          const scalar_t e = std::exp(table.d2[q] * k);
          gwn += g[q] * e;
          // d(occ)/d(d²) = w·e·k; d(d²)/da = −2(1 − t)(p − nearest),
          // d(d²)/db = −2t(p − nearest); the t-dependence drops out (t is
          // either clamped or at the distance minimum).
          const scalar_t gd2 = g[q] * wp[n] * e * k;
          const scalar_t tt = table.t[q];
          const scalar_t ax = p[2 * s], ay = p[2 * s + 1], bx = p[2 * s + 2], by = p[2 * s + 3];
          const scalar_t dx = (static_cast<scalar_t>(j) + scalar_t(0.5)) - (ax + tt * (bx - ax));
          const scalar_t dy = (static_cast<scalar_t>(i) + scalar_t(0.5)) - (ay + tt * (by - ay));
          const scalar_t ca = gd2 * scalar_t(-2) * (1 - tt), cb = gd2 * scalar_t(-2) * tt;
          gq[2 * s] += ca * dx;
          gq[2 * s + 1] += ca * dy;
          gq[2 * s + 2] += cb * dx;
          gq[2 * s + 3] += cb * dy;
        }
      }
      gw[n] = gwn;
    }
  });
}

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

Canvas canvas_from(AutogradContext* ctx) {
  return {ctx->saved_data["height"].toInt(), ctx->saved_data["width"].toInt(),
          ctx->saved_data["sigma"].toDouble(), ctx->saved_data["radius"].toDouble()};
}

struct PolylineRasterFunction : torch::autograd::Function<PolylineRasterFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& polylines,
                            const at::Tensor& weights, int64_t height, int64_t width, double sigma,
                            double radius) {
    const at::Tensor p = polylines.contiguous(), w = weights.contiguous();
    ctx->save_for_backward({p, w});
    ctx->saved_data["height"] = height;
    ctx->saved_data["width"] = width;
    ctx->saved_data["sigma"] = sigma;
    ctx->saved_data["radius"] = radius;
    const Canvas c{height, width, sigma, radius};
    at::Tensor out = at::empty({p.size(0), height, width}, p.options());
    AT_DISPATCH_FLOATING_TYPES(p.scalar_type(), "polyline_raster_fast_forward",
                               [&] { forward_kernel<scalar_t>(p, w, c, out); });
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const Canvas c = canvas_from(ctx);
    const at::Tensor g = grad_outputs[0].contiguous();
    at::Tensor gp = at::empty_like(saved[0]);
    at::Tensor gw = at::empty_like(saved[1]);
    AT_DISPATCH_FLOATING_TYPES(saved[0].scalar_type(), "polyline_raster_fast_backward", [&] {
      backward_kernel<scalar_t>(saved[0], saved[1], c, g, gp, gw);
    });
    return {gp, gw, at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

at::Tensor polyline_raster_fast(const at::Tensor& polylines, const at::Tensor& weights,
                                int64_t height, int64_t width, double sigma, double radius) {
  RECORD_FUNCTION("dtcl::polyline_raster", std::vector<c10::IValue>({polylines, weights}));
  return PolylineRasterFunction::apply(polylines, weights, height, width, sigma, radius);
}

}  // namespace dtcl::ops::detail
