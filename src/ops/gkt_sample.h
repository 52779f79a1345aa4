// GKT fixed-kernel sampling (the core of MapTR's GeometryKernelAttention,
// model.md §3.2), used by the DTCLMapper-b spatial cross-attention.
//
// For every (image, query, head) the head's projected anchor picks a fixed
// kh×kw window of integer pixels around it on each level — no learned offsets,
// no bilinear interpolation, taps outside the map clamped to the border — and
// the window's values are summed with the (already softmaxed) attention
// weights. In DTCLMapper-b the "images" are the B·N_cam camera feature maps,
// the 4 heads are the 4 pillar anchors of a BEV query projected into that
// camera (one anchor per head, 64 channels per head) and the kernel is 3×5.
//
//   // 6 cameras, 20000 BEV queries, 4 anchors-as-heads of 64 ch, one 15x25 level
//   at::Tensor out = dtcl::ops::gkt_sample(value,    // [6, 375, 4, 64]
//                                          shapes,   // int64 [[15, 25]]
//                                          starts,   // int64 [0]
//                                          anchors,  // [6, 20000, 4, 2] in [0, 1]
//                                          weights); // [6, 20000, 4, 1, 15]
//   // out: [6, 20000, 256]; the caller masks cameras a query does not hit
//   // and averages over the hit cameras.
//
// Tap k = ky·kw + kx (row-major, y outer) sits at offset (dx, dy) =
// (kx − kw/2, ky − kh/2) from the anchor: for level l of size (H_l, W_l)
//   col = clamp(round(x·W_l + dx), 0, W_l − 1),
//   row = clamp(round(y·H_l + dy), 0, H_l − 1),
// with round = round-half-to-even (torch.round). Anchor coordinates must be
// finite. The result is differentiable w.r.t. value and attention_weights;
// the tap positions are piecewise constant, so the gradient w.r.t.
// reference_points is zero (the fast kernel returns zeros; in the reference
// the integer cast ends the graph, so autograd leaves that gradient undefined).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// The fixed sampling window, odd sizes; DTCLMapper-b uses (3, 5).
struct GktKernelSize {
  int64_t height = 3;  ///< kh, rows of the window (y offsets −kh/2..kh/2)
  int64_t width = 5;   ///< kw, columns of the window (x offsets −kw/2..kw/2)
  int64_t taps() const { return height * width; }
};

/// value [B, S, H, Dh] (S = Σ_l H_l·W_l, levels concatenated row-major);
/// spatial_shapes int64 [L, 2] (H_l, W_l); level_start_index int64 [L];
/// reference_points [B, Q, H, 2]: per head one anchor, normalised (x, y)
/// (x = column / W, y = row / H; the same anchor on every level);
/// attention_weights [B, Q, H, L, K] with K = kernel.taps() (tap order above).
/// value, reference_points and attention_weights share one floating dtype and
/// device. Returns [B, Q, H·Dh].
at::Tensor gkt_sample(const at::Tensor& value, const at::Tensor& spatial_shapes,
                      const at::Tensor& level_start_index, const at::Tensor& reference_points,
                      const at::Tensor& attention_weights, GktKernelSize kernel = {},
                      KernelImpl impl = KernelImpl::kAuto);

}  // namespace dtcl::ops
