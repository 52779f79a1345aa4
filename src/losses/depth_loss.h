// LSS depth supervision (model.md §3.3): binned BCE on foreground cells.
//
// The LiDAR depth map (metres at image resolution, 0 = no return) is reduced
// to the depth-feature grid by taking, per (H/h × W/w) patch, the minimum
// non-zero depth; a cell's bin is floor((d − dmin) / step), kept when in
// [0, D). With the one-hot target t over D bins and the predicted softmax
// probabilities p,
//   loss = Σ_{fg cells} Σ_bins BCE(p, t) / max(1, #fg cells)
// (unweighted; the criterion multiplies by loss.depth.weight).
//
//   auto t = losses::depth_targets(batch.current.depth, 15, 25, 1.0, 0.5, 68);
//   auto l = losses::depth_loss(pred.depth, t);
#pragma once

#include <ATen/ATen.h>

namespace dtcl::losses {

/// depth_m: float [B, N, H, W] metres (0 = none); H, W multiples of h, w.
/// Returns float [B, N, D, h, w] one-hot targets (all-zero for background).
at::Tensor depth_targets(const at::Tensor& depth_m, int64_t h, int64_t w, double dmin,
                         double step, int64_t num_bins);

/// probs: float [B, N, D, h, w] (softmax over D); targets from depth_targets.
at::Tensor depth_loss(const at::Tensor& probs, const at::Tensor& targets);

}  // namespace dtcl::losses
