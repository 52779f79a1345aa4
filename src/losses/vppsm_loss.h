// VPPSM supervision on the raster targets (model.md §5.7, paper §III-D).
//
// Discriminative instance-map loss (HDMapNet form, paper normalisation): per
// sample, e_p ∈ R^D is the D-channel embedding of pixel p (D = channels of
// MapPredictions::instance_maps), the K non-empty GT instance masks give
// centres μ_k = mean_{p∈k} e_p, and
//   L_var  = 1/K Σ_k mean_{p∈k} max(0, ‖e_p − μ_k‖ − δ_v)²
//   L_dist = 1/(K(K−1)) Σ_{a≠b} max(0, δ_d − ‖μ_a − μ_b‖)²      (0 when K < 2)
// both averaged over the batch (samples without instances contribute 0).
// Semantic: per-pixel cross-entropy with class weights, plain mean over the
// non-ignored pixels (ignore label 255).
//
//   auto d = losses::discriminative_loss(pred.instance_maps, targets.instance_masks, 0.5, 3.0);
//   auto total = 1.0 * d.var + 0.1 * d.dist;
#pragma once

#include <ATen/ATen.h>

#include <vector>

namespace dtcl::losses {

struct DiscriminativeTerms {
  at::Tensor var;   ///< unweighted L_var (float scalar)
  at::Tensor dist;  ///< unweighted L_dist (float scalar)
};

/// embeddings: float [B, D, H, W]; masks[b]: uint8/bool [M_b + 1, H, W]
/// (channel 0 conventionally empty; any empty channel is skipped).
DiscriminativeTerms discriminative_loss(const at::Tensor& embeddings,
                                        const std::vector<at::Tensor>& masks, double delta_v,
                                        double delta_d);

/// logits: float [B, C + 1, H, W]; labels: int64 [B, H, W] in [0, C] or 255;
/// class_weights: C + 1 values. Unweighted by the loss weight.
at::Tensor semantic_ce_loss(const at::Tensor& logits, const at::Tensor& labels,
                            const std::vector<double>& class_weights);

}  // namespace dtcl::losses
