// GKT fixed-kernel sampling: checks, dispatch and the pure-ATen reference
// (integer tap indices, one index_select of value rows, a batched matmul with
// the weights; autograd differentiates it).
#include "ops/gkt_sample.h"

#include "ops/detail/kernels.h"

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "gkt_sample";

/// Tap indices along one axis: clamp(round(a·n + offset), 0, n − 1) for every
/// offset; `a` [..] -> [.., K]. Clamping to [−1, n] before rounding keeps huge
/// anchors representable and does not change the result.
at::Tensor tap_index(const at::Tensor& a, int64_t n, const at::Tensor& offsets) {
  const at::Tensor pos = (a * static_cast<double>(n)).unsqueeze(-1) + offsets;
  return at::round(pos.clamp(-1.0, static_cast<double>(n))).clamp(0, n - 1).to(at::kLong);
}

at::Tensor reference(const at::Tensor& value, const detail::LevelLayout& levels,
                     const at::Tensor& ref, const at::Tensor& weights, GktKernelSize kernel) {
  const int64_t B = value.size(0), S = value.size(1), H = value.size(2), Dh = value.size(3);
  const int64_t Q = ref.size(1), K = kernel.taps();
  const auto opt = value.options();
  // Offsets of tap k = ky·kw + kx.
  const at::Tensor ks = at::arange(K, opt.dtype(at::kLong));
  const at::Tensor dx = (ks % kernel.width - kernel.width / 2).to(opt.dtype());
  const at::Tensor dy = (ks.div(kernel.width, "floor") - kernel.height / 2).to(opt.dtype());
  // Row of value.view({B·S·H, Dh}) holding (b, s, h) is (b·S + s)·H + h.
  const at::Tensor bh = (at::arange(B, opt.dtype(at::kLong)).view({B, 1, 1, 1}) * S * H +
                         at::arange(H, opt.dtype(at::kLong)).view({1, 1, H, 1}));
  const at::Tensor rows_of_value = value.reshape({B * S * H, Dh});
  at::Tensor out = at::zeros({B, Q, H, 1, Dh}, opt);
  for (int64_t l = 0; l < levels.num_levels(); ++l) {
    const int64_t hl = levels.height[l], wl = levels.width[l];
    const at::Tensor col = tap_index(ref.select(-1, 0), wl, dx);  // [B, Q, H, K]
    const at::Tensor row = tap_index(ref.select(-1, 1), hl, dy);
    const at::Tensor s = levels.start[l] + row * wl + col;
    const at::Tensor idx = bh + s * H;
    const at::Tensor taps = rows_of_value.index_select(0, idx.reshape({-1})).view({B, Q, H, K, Dh});
    out = out + at::matmul(weights.select(3, l).unsqueeze(3), taps);  // [B, Q, H, 1, Dh]
  }
  return out.view({B, Q, H * Dh});
}

}  // namespace

at::Tensor gkt_sample(const at::Tensor& value, const at::Tensor& spatial_shapes,
                      const at::Tensor& level_start_index, const at::Tensor& reference_points,
                      const at::Tensor& attention_weights, GktKernelSize kernel, KernelImpl impl) {
  TORCH_CHECK(value.dim() == 4, kOp, ": expected value [B, S, H, Dh], got ", value.sizes());
  TORCH_CHECK(at::isFloatingType(value.scalar_type()), kOp, ": expected floating value, got ",
              value.scalar_type());
  TORCH_CHECK(
      kernel.height > 0 && kernel.width > 0 && kernel.height % 2 == 1 && kernel.width % 2 == 1, kOp,
      ": expected an odd positive kernel size, got (", kernel.height, ", ", kernel.width, ")");
  const int64_t B = value.size(0), H = value.size(2);
  const auto& ref = reference_points;
  TORCH_CHECK(ref.dim() == 4 && ref.size(0) == B && ref.size(2) == H && ref.size(3) == 2, kOp,
              ": expected reference_points [", B, ", Q, ", H, ", 2], got ", ref.sizes());
  const int64_t Q = ref.size(1);
  const int64_t L = spatial_shapes.dim() == 2 ? spatial_shapes.size(0) : -1;
  TORCH_CHECK(attention_weights.sizes() == at::IntArrayRef({B, Q, H, L, kernel.taps()}), kOp,
              ": expected attention_weights [", B, ", ", Q, ", ", H, ", ", L, ", ", kernel.taps(),
              "], got ", attention_weights.sizes());
  TORCH_CHECK(ref.scalar_type() == value.scalar_type() &&
                  attention_weights.scalar_type() == value.scalar_type(),
              kOp, ": expected one dtype for value, reference_points and attention_weights, got ",
              value.scalar_type(), ", ", ref.scalar_type(), ", ", attention_weights.scalar_type());
  TORCH_CHECK(ref.device() == value.device() && attention_weights.device() == value.device(), kOp,
              ": expected value, reference_points and attention_weights on one device");
  const detail::LevelLayout levels =
      detail::read_level_layout(spatial_shapes, level_start_index, value.size(1), kOp);
  if (use_fast_kernel(impl, value, kOp)) {
    return detail::gkt_sample_fast(value, levels, ref, attention_weights, kernel.height,
                                   kernel.width);
  }
  return reference(value, levels, ref, attention_weights, kernel);
}

}  // namespace dtcl::ops
