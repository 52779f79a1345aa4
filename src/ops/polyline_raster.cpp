// Polyline soft rasteriser: checks, dispatch and the pure-ATen reference.
//
// The reference finds each pixel's nearest segment without autograd (a dense
// [P − 1, H·W] distance table per polyline, argmin = first minimum), then
// recomputes the distance to that segment differentiably. The gradient of a
// min is the gradient of its arg-minimum, so this is the exact autograd
// gradient of the dense formula at a fraction of its memory.
#include "ops/polyline_raster.h"

#include "ops/detail/kernels.h"

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "polyline_raster";

/// Squared distance of points p [.., 2] to segments (a, b) [.., 2] and the
/// clamped projection parameter t. A degenerate segment (a = b) has t = 0.
std::pair<at::Tensor, at::Tensor> point_segment_d2(const at::Tensor& p, const at::Tensor& a,
                                                   const at::Tensor& b) {
  const at::Tensor ab = b - a;
  const at::Tensor ap = p - a;
  const at::Tensor len2 = (ab * ab).sum(-1);
  // A safe denominator (not a where() on the quotient) keeps 0/0 out of the
  // backward pass too.
  const at::Tensor denom = at::where(len2 > 0, len2, at::ones_like(len2));
  const at::Tensor t = ((ap * ab).sum(-1) / denom).clamp(0, 1);
  const at::Tensor diff = ap - t.unsqueeze(-1) * ab;
  return {(diff * diff).sum(-1), t};
}

at::Tensor reference(const at::Tensor& pts, const at::Tensor& w, const PolylineRasterOptions& o) {
  const int64_t N = pts.size(0), P = pts.size(1), H = o.height, W = o.width;
  const auto opt = pts.options();
  const at::Tensor cols = at::arange(W, opt).add(0.5).repeat({H});
  const at::Tensor rows = at::arange(H, opt).add(0.5).repeat_interleave(W);
  const at::Tensor pix = at::stack({cols, rows}, -1);                         // [H·W, 2]
  const at::Tensor a = pts.narrow(1, 0, P - 1), b = pts.narrow(1, 1, P - 1);  // [N, S, 2]
  at::Tensor nearest = at::empty({N, H * W}, opt.dtype(at::kLong));
  {
    at::NoGradGuard no_grad;
    for (int64_t n = 0; n < N; ++n) {
      const auto d2 = point_segment_d2(pix.unsqueeze(0), a[n].unsqueeze(1), b[n].unsqueeze(1));
      nearest[n] = d2.first.argmin(0);  // [S, H·W] -> [H·W]
    }
  }
  const at::Tensor idx = nearest.unsqueeze(-1).expand({N, H * W, 2});
  const at::Tensor a_sel = a.gather(1, idx), b_sel = b.gather(1, idx);  // [N, H·W, 2]
  const at::Tensor d2 = point_segment_d2(pix.unsqueeze(0), a_sel, b_sel).first;
  const double radius = o.cutoff * o.sigma;
  const at::Tensor occ = w.unsqueeze(1) * at::exp(d2 * (-0.5 / (o.sigma * o.sigma))) *
                         (d2 <= radius * radius).to(opt.dtype());
  return occ.view({N, H, W});
}

}  // namespace

at::Tensor polyline_raster(const at::Tensor& polylines, const at::Tensor& weights,
                           const PolylineRasterOptions& options, KernelImpl impl) {
  TORCH_CHECK(polylines.dim() == 3 && polylines.size(1) >= 2 && polylines.size(2) == 2, kOp,
              ": expected polylines [N, P >= 2, 2], got ", polylines.sizes());
  TORCH_CHECK(at::isFloatingType(polylines.scalar_type()), kOp,
              ": expected floating polylines, got ", polylines.scalar_type());
  TORCH_CHECK(weights.dim() == 1 && weights.size(0) == polylines.size(0), kOp,
              ": expected weights [", polylines.size(0), "], got ", weights.sizes());
  TORCH_CHECK(
      weights.scalar_type() == polylines.scalar_type() && weights.device() == polylines.device(),
      kOp, ": expected weights of the polylines' dtype and device");
  TORCH_CHECK(options.height > 0 && options.width > 0, kOp, ": expected a positive canvas, got ",
              options.height, " x ", options.width);
  TORCH_CHECK(options.sigma > 0 && options.cutoff > 0, kOp,
              ": expected positive sigma and cutoff, got ", options.sigma, ", ", options.cutoff);
  if (use_fast_kernel(impl, polylines, kOp)) {
    return detail::polyline_raster_fast(polylines, weights, options.height, options.width,
                                        options.sigma, options.cutoff * options.sigma);
  }
  return reference(polylines, weights, options);
}

}  // namespace dtcl::ops
