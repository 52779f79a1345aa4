// LSS depth supervision (model.md §3.3): binned BCE on foreground cells.
// Two reductions (loss.depth.form, losses/loss_config.h):
//   all_bins  Σ_{fg cells} Σ_bins BCE(p, t) / max(1, #fg cells) — BEVDepth's
//             get_depth_loss (fg = a cell whose target has a bin), as
//             spec/model.md §3.3 writes DTCLMapper-l's;
//   true_bin  Σ_{fg cells} −log p_true / max(1, #fg cells) — MapTRv2's
//             LSSTransform.get_depth_loss (maptr/modules/encoder.py, the same
//             in DTCLMapper's release): its mask is element-wise
//             (depth_labels > 0), so only the true bin of each foreground
//             cell enters, and the count is the number of those elements
//             (= #fg cells, one-hot targets).
// Both return the sum and the count (losses/loss_sum.h); BCE is ATen's
// binary_cross_entropy (log clamped at −100, as F.binary_cross_entropy).
//
// The LiDAR depth map (metres at image resolution, 0 = no return) is reduced
// to the depth-feature grid by taking, per (H/h × W/w) patch, the minimum
// non-zero depth; a cell's bin is floor((d − dmin) / step), kept when in
// [0, D). With the one-hot target t over D bins and the predicted softmax
// probabilities p, the loss is unweighted (the criterion multiplies by
// loss.depth.weight).
//
//   auto t = losses::depth_targets(batch.current.depth, 15, 25, 1.0, 0.5, 68);
//   auto l = losses::depth_loss(pred.depth, t, DepthLossForm::kTrueBin).normalized();
#pragma once

#include <ATen/ATen.h>

#include "losses/loss_config.h"
#include "losses/loss_sum.h"

namespace dtcl::losses {

/// depth_m: float [B, N, H, W] metres (0 = none); H, W multiples of h, w.
/// Returns float [B, N, D, h, w] one-hot targets (all-zero for background).
at::Tensor depth_targets(const at::Tensor& depth_m, int64_t h, int64_t w, double dmin, double step,
                         int64_t num_bins);

/// probs: float [B, N, D, h, w] (softmax over D); targets from
/// depth_targets. Returns the BCE sum of `form` and its count.
LossSum depth_loss(const at::Tensor& probs, const at::Tensor& targets, DepthLossForm form);

}  // namespace dtcl::losses
