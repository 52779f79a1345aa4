// Multi-scale deformable attention: argument checks, dispatch and the pure-ATen
// reference (one grid_sample per level, as mmcv's
// multi_scale_deformable_attn_pytorch does).
#include "ops/ms_deform_attn.h"

#include "ops/detail/kernels.h"

namespace dtcl::ops {
namespace {

constexpr const char* kOp = "ms_deform_attn";

at::Tensor reference(const at::Tensor& value, const detail::LevelLayout& levels,
                     const at::Tensor& loc, const at::Tensor& weights) {
  const int64_t B = value.size(0), H = value.size(2), Dh = value.size(3);
  const int64_t Q = loc.size(1), L = loc.size(3), P = loc.size(4);
  // grid_sample wants [-1, 1]; with align_corners=false its pixel is
  // ((g + 1) * W - 1) / 2 = loc * W - 0.5, the mmcv convention.
  const at::Tensor grid = loc * 2 - 1;
  std::vector<at::Tensor> sampled;
  sampled.reserve(L);
  for (int64_t l = 0; l < L; ++l) {
    const int64_t hl = levels.height[l], wl = levels.width[l];
    const at::Tensor v = value.narrow(1, levels.start[l], hl * wl)
                             .permute({0, 2, 3, 1})
                             .reshape({B * H, Dh, hl, wl});
    const at::Tensor g = grid.select(3, l).permute({0, 2, 1, 3, 4}).reshape({B * H, Q, P, 2});
    sampled.push_back(at::grid_sampler(v, g, /*interpolation_mode=bilinear*/ 0,
                                       /*padding_mode=zeros*/ 0, /*align_corners=*/false));
  }
  const at::Tensor stacked = at::stack(sampled, -2);  // [B*H, Dh, Q, L, P]
  const at::Tensor w = weights.permute({0, 2, 1, 3, 4}).reshape({B * H, 1, Q, L, P});
  const at::Tensor out = (stacked * w).sum({-1, -2});  // [B*H, Dh, Q]
  return out.view({B, H * Dh, Q}).transpose(1, 2).contiguous();
}

}  // namespace

at::Tensor ms_deform_attn(const at::Tensor& value, const at::Tensor& spatial_shapes,
                          const at::Tensor& level_start_index, const at::Tensor& sampling_locations,
                          const at::Tensor& attention_weights, KernelImpl impl) {
  TORCH_CHECK(value.dim() == 4, kOp, ": expected value [B, S, H, Dh], got ", value.sizes());
  TORCH_CHECK(at::isFloatingType(value.scalar_type()), kOp, ": expected floating value, got ",
              value.scalar_type());
  const int64_t B = value.size(0), H = value.size(2);
  const int64_t L = spatial_shapes.dim() == 2 ? spatial_shapes.size(0) : -1;
  const auto& loc = sampling_locations;
  TORCH_CHECK(loc.dim() == 6 && loc.size(0) == B && loc.size(2) == H && loc.size(3) == L &&
                  loc.size(5) == 2,
              kOp, ": expected sampling_locations [", B, ", Q, ", H, ", ", L, ", P, 2], got ",
              loc.sizes());
  const int64_t Q = loc.size(1), P = loc.size(4);
  TORCH_CHECK(attention_weights.sizes() == at::IntArrayRef({B, Q, H, L, P}), kOp,
              ": expected attention_weights [", B, ", ", Q, ", ", H, ", ", L, ", ", P, "], got ",
              attention_weights.sizes());
  TORCH_CHECK(loc.scalar_type() == value.scalar_type() &&
                  attention_weights.scalar_type() == value.scalar_type(),
              kOp, ": expected one dtype for value, sampling_locations and attention_weights, got ",
              value.scalar_type(), ", ", loc.scalar_type(), ", ", attention_weights.scalar_type());
  TORCH_CHECK(loc.device() == value.device() && attention_weights.device() == value.device(), kOp,
              ": expected value, sampling_locations and attention_weights on one device");
  const detail::LevelLayout levels =
      detail::read_level_layout(spatial_shapes, level_start_index, value.size(1), kOp);
  if (use_fast_kernel(impl, value, kOp)) {
    return detail::ms_deform_attn_fast(value, levels, loc, attention_weights);
  }
  return reference(value, levels, loc, attention_weights);
}

}  // namespace dtcl::ops
