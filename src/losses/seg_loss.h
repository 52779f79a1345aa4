// MapTRv2's auxiliary segmentation losses (maptr/losses/simple_loss.py
// SimpleLoss: torch.nn.BCEWithLogitsLoss(pos_weight) with its default
// element mean, × loss_weight). With logits x, targets y ∈ {0, 1} and
// pos_weight w, per element
//   ℓ = −(w · y · log σ(x) + (1 − y) · log(1 − σ(x)))
// and the term is Σ ℓ / (number of elements), the count returned beside
// the sum. loss_seg: BEV logits [B, S, H, W] against the BEV mask
// (pos_weight 4.0, weight 1.0 in maptrv2_nusc_r50_24ep.py); loss_pv_seg:
// perspective logits [B, N, S, h, w] (pos_weight 1.0, weight 2.0).
//
//   auto s = losses::seg_bce_loss(pred.seg, seg_targets(batch.current.targets.bev_seg_mask,
//   1), 4.0); at::Tensor loss_seg = s.normalized() * 1.0;
#pragma once

#include <ATen/ATen.h>

#include "losses/loss_sum.h"

namespace dtcl::losses {

/// The target of S-channel logits from a per-class mask (uint8, class
/// channel at `class_dim`): S = 1 → the union over classes (MapTRv2's
/// seg_classes = 1 mask, every GT line drawn into one channel); S = the
/// class count → the mask itself. Returns float [.., S, ..] with 0 / 1.
at::Tensor seg_targets(const at::Tensor& class_mask, int64_t num_logits, int64_t class_dim);

/// Σ of the element-wise BCE-with-logits with `pos_weight` over every
/// element, and the element count. logits and targets: same shape, float.
LossSum seg_bce_loss(const at::Tensor& logits, const at::Tensor& targets, double pos_weight);

}  // namespace dtcl::losses
