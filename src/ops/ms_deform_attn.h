// Multi-scale deformable attention (mmcv MultiScaleDeformableAttention core).
//
// Each (batch, query, head) sums, over levels l and points p, the bilinearly
// sampled value of level l at sampling_locations[b, q, h, l, p] weighted by
// attention_weights[b, q, h, l, p]. Used by the decoder cross-attention, the
// temporal self-attention and BEVFormer's deformable spatial cross-attention.
//
//   // decoder: 1000 queries, 8 heads of 32 ch, one 200x100 BEV level, 4 points
//   at::Tensor shapes = at::tensor({200, 100}, at::kLong).view({1, 2});
//   at::Tensor starts = at::zeros({1}, at::kLong);
//   at::Tensor out = dtcl::ops::ms_deform_attn(value,   // [1, 20000, 8, 32]
//                                              shapes, starts,
//                                              loc,     // [1, 1000, 8, 1, 4, 2]
//                                              weights  // [1, 1000, 8, 1, 4]
//   );                                                   // -> [1, 1000, 256]
//
// Semantics are grid_sample's bilinear, padding zeros, align_corners=false:
// pixel = loc * W - 0.5 (resp. H), taps outside the map contribute zero. The
// fast kernel is differentiable once (value, sampling_locations,
// attention_weights); double backward is not supported through it.
#pragma once

#include <ATen/core/Tensor.h>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// value [B, S, H, Dh] (S = Σ_l H_l·W_l, levels concatenated row-major); spatial_shapes int64 [L,
/// 2] (H_l, W_l); level_start_index int64 [L]; sampling_locations [B, Q, H, L, P, 2] normalised (x,
/// y) in [0, 1] (grid_sample align_corners=false convention: pixel = loc·W − 0.5, zero outside);
/// attention_weights [B, Q, H, L, P]. Returns [B, Q, H·Dh].
/// value, sampling_locations and attention_weights share one floating dtype
/// (float or double) and device; spatial_shapes / level_start_index may live
/// on any device (they are read on the host).
at::Tensor ms_deform_attn(const at::Tensor& value, const at::Tensor& spatial_shapes,
                          const at::Tensor& level_start_index, const at::Tensor& sampling_locations,
                          const at::Tensor& attention_weights, KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
