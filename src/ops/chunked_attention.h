// Memory-efficient scaled dot-product attention: the decoder's
// self-attention (joint over all point queries, and MapTRv2's decoupled
// inter-/intra-instance forms) without the [BH, S_q, S_k] score tensor.
//
//   out = dropout(softmax(q · kᵀ, masked −∞ where `blocked`)) · v
//
// q is already scaled by 1/√Dh (the caller's projection does it). The fast
// kernel walks blocks of queries × keys: per query block it runs an online
// softmax over the key blocks (running row maximum m and sum l, the partial
// output rescaled by exp(m_old − m_new) whenever the maximum grows) and keeps
// only m, l and the output for backward; the backward recomputes each block's
// probabilities p = exp(s − m) / l and uses D_i = dO_i · O_i for the softmax
// term. Peak extra memory is a few blocks of kAttentionBlockBytes instead of
// several [BH, S_q, S_k] tensors (MapTR-v1's joint attention over 350 × 20
// point queries: 1.57 GB per score tensor per layer).
//
// Attention dropout (`training` and dropout_p > 0) draws its keep mask with
// the default CPU generator exactly as at::dropout does (one bernoulli_(1 − p)
// over [BH, S_q, S_k], row-major), so a seeded run drops the same weights on
// both implementations (ops::bernoulli_fill draws them, bit for bit
// bernoulli_'s); the fast kernel keeps the mask for its backward, as float
// when it is no larger than one tile, else as bool (1 byte per weight).
//
//   at::Tensor o = dtcl::ops::chunked_attention(q, k, v,   // [8, 7000, 32] each
//                                               blocked,   // bool [7000, 7000]
//                                               0.1, /*training=*/true);
//   // o: [8, 7000, 32]
//
// A shared mask that blocks exactly the pairs across two groups of queries,
// [0, s) and [s, S) (the hybrid one-to-one / one-to-many mask,
// models::hybrid_attention_mask), runs as two unmasked attentions over the
// diagonal blocks: the same result to float rounding without the blocked
// products (350 decoupled instance queries 50 + 300: 24 % fewer).
//
// A row whose keys are all blocked gives NaN, as the plain softmax does.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "ops/kernel_impl.h"

namespace dtcl::ops {

/// Bytes of one [BH, query block, key block] float tile of the fast kernel
/// (its working set is a few such tiles).
constexpr int64_t kAttentionBlockBytes = int64_t{128} << 20;
/// Keys per block: the online softmax spans the key blocks of longer rows.
constexpr int64_t kAttentionKeyBlock = 4096;

/// Block sizes of the fast kernel; 0 = chosen from kAttentionBlockBytes and
/// kAttentionKeyBlock. Tests set small ones to exercise the block seams.
struct AttentionBlocks {
  int64_t queries = 0;  ///< queries per block
  int64_t keys = 0;     ///< keys per block
};

/// q [BH, S_q, D], k [BH, S_k, D], v [BH, S_k, Dv] (one floating dtype, one
/// device; BH = batch·heads); blocked: bool [S_q, S_k] (shared by all BH) or
/// [BH, S_q, S_k], true = masked, or undefined (nothing masked); dropout_p in
/// [0, 1), applied only when `training`. Returns [BH, S_q, Dv],
/// differentiable w.r.t. q, k and v.
at::Tensor chunked_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                             const at::Tensor& blocked, double dropout_p, bool training,
                             KernelImpl impl = KernelImpl::kAuto, AttentionBlocks blocks = {});

}  // namespace dtcl::ops
