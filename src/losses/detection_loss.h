// MapTR detection losses of one decoder layer (model.md §6.2):
//
//   loss_cls = w_cls · Σ_{q,c} focal(σ(x_qc), t_qc) / N_pos     (α, γ; t one-hot, bg = 0)
//   loss_pts = w_pts · Σ_{matched} |p̂ − p*|₁ / N_pos            (normalised points,
//                                                                 GT in the matched ordering)
//   loss_dir = w_dir · Σ_{matched} Σ_j (1 − cos(ê_j, e*_j)) / N_pos  (consecutive
//                                                                 segments, metres)
//
// N_pos is the number of matched pairs of the batch, averaged over processes
// by the caller (Criterion's num_pos hook) and clamped to >= 1.
//
//   auto m = match_layers(...);               // losses/map_matcher.h
//   auto t = detection_loss(cls[l], pts[l], m[l], gts, num_pos, opts);
#pragma once

#include <ATen/ATen.h>

#include <vector>

#include "losses/map_matcher.h"

namespace dtcl::losses {

/// Weighted terms of one layer; each a float32 scalar.
struct DetectionTerms {
  at::Tensor cls, pts, dir;
};

struct DetectionLossOptions {
  double cls_weight = 2.0;
  double pts_weight = 5.0;
  double dir_weight = 0.005;
  double alpha = 0.25;
  double gamma = 2.0;
  bool with_dir = true;  ///< false: dir = 0 (release's decoder layer 0)
  Range2d range;         ///< to denormalise for the direction loss
};

/// Sigmoid focal loss summed over all elements (no normalisation):
/// logits and targets float [...], targets in {0, 1}.
at::Tensor sigmoid_focal_sum(const at::Tensor& logits, const at::Tensor& targets, double alpha,
                             double gamma);

/// The three terms of one decoder layer.
///   cls_logits: float [B, Q, C]; points: float [B, Q, P, 2] normalised.
///   matches[b], targets[b]: from map_matcher.h.  num_pos: the normaliser.
DetectionTerms detection_loss(const at::Tensor& cls_logits, const at::Tensor& points,
                              const std::vector<Match>& matches,
                              const std::vector<NormalizedTargets>& targets, double num_pos,
                              const DetectionLossOptions& opt);

}  // namespace dtcl::losses
