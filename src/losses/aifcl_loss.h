// AIFCL — aggregated-instance-feature contrastive loss (decision 4; paper
// Algorithm 1, Eq. 11–14).
//
// Per sample and class c:
//   v   = up to max_v current instances of class c with the best instance
//         score (lowest matching cost against the GT: the score "under the
//         supervision of ground truth"), embedding with gradient;
//   k⁺  = the nearest class-c history instance (box centres in metres, the
//         history centre moved into the current frame by history2current_se2),
//         if within `radius`; a v without one is skipped;
//   k⁻  = the num_negatives best-scored current instances of every other label
//         (detached), plus last step's embeddings of those labels when the
//         memory bank is on.
//   L   = log(1 + Σ_c Σ_v Σ_{k⁻} exp(v·k⁻ − v·k⁺)) = softplus(logsumexp(...)),
// averaged over the batch; empty sets contribute 0 (never −inf or NaN).
// The loss is unweighted (the criterion multiplies by λa).
//
//   losses::AifclInputs cur = losses::aifcl_instances(pts, emb, matches, gts, range);
//   losses::AifclInputs his = losses::aifcl_instances(h_pts, h_emb, h_matches, h_gts, range);
//   auto l = losses::aifcl_loss(cur, his, h2c_se2, 3, opt, &memory);
#pragma once

#include <ATen/ATen.h>

#include <array>
#include <vector>

#include "losses/map_matcher.h"

namespace dtcl::losses {

/// The matched instances of one sample that take part in AIFCL.
struct AifclInstances {
  at::Tensor labels;      ///< int64 [M] class (of the matched GT)
  at::Tensor cost;        ///< float [M] matching cost (lower = better score)
  at::Tensor embeddings;  ///< float [M, D]
  at::Tensor centres;     ///< float [M, 2] box centre in metres, own frame
  int64_t size() const { return labels.defined() ? labels.size(0) : 0; }
};
using AifclInputs = std::vector<AifclInstances>;  ///< one per sample

/// Builds the per-sample instances from last-layer predictions.
///   points: float [B, Q, P, 2] normalised; embeddings: float [B, Q, D];
///   matches[b], targets[b]: the last layer's matching (map_matcher.h).
AifclInputs aifcl_instances(const at::Tensor& points, const at::Tensor& embeddings,
                            const std::vector<Match>& matches,
                            const std::vector<NormalizedTargets>& targets, const Range2d& range);

/// The instances of several history frames as one set in the current frame:
/// frames[k] (the frame k+1 steps back, centres in its own model frame) moved
/// by history2current_se2[:, k] (float [B, K, 3, 3]) and concatenated per
/// sample. Feed the result to aifcl_loss with identity transforms, so the
/// positive of a v is searched over every history frame.
AifclInputs merge_history_frames(const std::vector<AifclInputs>& frames,
                                 const at::Tensor& history2current_se2);

/// Negatives carried over from the previous training step (release's
/// MemoryBank); owned by the trainer, updated by aifcl_loss.
struct AifclMemory {
  std::vector<at::Tensor> bank;  ///< bank[c]: float [n_c, D], detached
};

struct AifclOptions {
  int max_v = 3;
  int num_negatives = 5;
  double radius = 2.0;  ///< metres
  bool memory_bank = false;
};

/// What Algorithm 1 chose in one call, for a step record: every anchor v
/// with its positive, and every negative of its (sample, class).
struct AifclTrace {
  /// (sample, class, v: row of the sample's current instances, k⁺: row of
  /// its history instances).
  std::vector<std::array<int64_t, 4>> pairs;
  /// (sample, class, negative's label, source: 0 = current instances /
  /// 1 = memory bank, row in that source).
  std::vector<std::array<int64_t, 5>> negatives;
  /// The memory bank as the call found it (bank_before[c]: [n_c, D]).
  std::vector<at::Tensor> bank_before;
};

/// cur, hist: one entry per sample; history2current_se2: float [B, 3, 3]
/// (history model frame → current model frame). `memory` may be null unless
/// opt.memory_bank; `trace` (may be null) receives the sets chosen. Returns a
/// float scalar.
at::Tensor aifcl_loss(const AifclInputs& cur, const AifclInputs& hist,
                      const at::Tensor& history2current_se2, int64_t num_classes,
                      const AifclOptions& opt, AifclMemory* memory, AifclTrace* trace = nullptr);

}  // namespace dtcl::losses
