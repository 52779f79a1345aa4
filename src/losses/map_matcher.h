// MapTR's one-to-one instance matcher (model.md §6.1): focal classification
// cost plus the ordered point L1 cost minimised over each GT's equivalent
// orderings, solved exactly by core/assignment.
//
//   losses::MatcherOptions opt;                 // weights 2 (cls) and 5 (pts)
//   Range2d range{-15, -30, 15, 30};
//   auto gt = losses::normalize_targets(labels_b, points_b, range);
//   losses::Match m = losses::match_instances(cls_logits_b, points_b_pred, gt, opt);
//   // m.pred_idx[i] ↔ m.gt_idx[i], GT drawn in ordering m.ordering[i]
#pragma once

#include <ATen/ATen.h>

#include <vector>

#include "core/geometry/range2d.h"
#include "core/geometry/range_tensor.h"

namespace dtcl::losses {

// normalize_points / denormalize_points: core/geometry/range_tensor.h.

/// One sample's ground truth, prepared for matching and losses.
struct NormalizedTargets {
  at::Tensor labels;  ///< int64 [G]
  at::Tensor points;  ///< float32 [G, S, P, 2] normalised; padded orderings hold 0
  at::Tensor valid;   ///< bool [G, S], false for padded orderings (-10000)
  int64_t size() const { return labels.defined() ? labels.size(0) : 0; }
};

/// Prepares data::MapTargets::{labels, points}[b] (metres, padded -10000).
/// An undefined or empty `labels` gives G = 0.
NormalizedTargets normalize_targets(const at::Tensor& labels, const at::Tensor& points_m,
                                    const Range2d& range);

/// The GT list repeated `k` times (one-to-many branch, decision 6).
NormalizedTargets repeat_targets(const NormalizedTargets& t, int64_t k);

struct MatcherOptions {
  double cls_weight = 2.0;  ///< focal cost weight
  double pts_weight = 5.0;  ///< ordered point L1 cost weight
  double alpha = 0.25;
  double gamma = 2.0;
  double eps = 1e-12;
};

/// The result of matching Q predictions against G GT of one sample.
struct Match {
  at::Tensor pred_idx;  ///< int64 [M] matched query indices, ascending
  at::Tensor gt_idx;    ///< int64 [M] matched GT indices
  at::Tensor ordering;  ///< int64 [M] the GT ordering with the lowest point cost
  at::Tensor cost;      ///< float32 [M] total matching cost of each pair (lower = better)
  int64_t size() const { return pred_idx.defined() ? pred_idx.size(0) : 0; }
};

/// Cost matrices of one sample (no gradient):
///   total [Q, G] = cls_weight·focal_cost + pts_weight·min_s L1(pred, gt_s);
///   best_ordering [Q, G] int64 = argmin_s (padded orderings never win).
struct MatchCost {
  at::Tensor total;
  at::Tensor best_ordering;
};

/// cls_logits: float [Q, C]; points: float [Q, P, 2] normalised.
MatchCost match_cost(const at::Tensor& cls_logits, const at::Tensor& points,
                     const NormalizedTargets& gt, const MatcherOptions& opt);

/// Exact min-cost one-to-one assignment of min(Q, G) pairs.
Match match_instances(const at::Tensor& cls_logits, const at::Tensor& points,
                      const NormalizedTargets& gt, const MatcherOptions& opt);

/// Matches every decoder layer and sample: cls_logits [L, B, Q, C], points
/// [L, B, Q, P, 2], targets[b]. Returns result[l][b].
std::vector<std::vector<Match>> match_layers(const at::Tensor& cls_logits, const at::Tensor& points,
                                             const std::vector<NormalizedTargets>& targets,
                                             const MatcherOptions& opt);

}  // namespace dtcl::losses
