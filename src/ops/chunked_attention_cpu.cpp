// Fast CPU kernel of the memory-efficient attention (chunked_attention.h).
//
// The work is a loop over tiles [BH, query block, key block]; every tile op
// is one call over all BH at once: the products through ops::batched_gemm
// (the BH matrices spread over the intra-op threads, one single-threaded
// sgemm each), the elementwise passes vectorised ATen calls (for float, four chains of them fused
// into one pass per row, attention_tile.h). Per query block the forward keeps the
// running row maximum m, the running sum l of exp(s − m) and the unnormalised output, and rescales
// the last two by exp(m_old − m_new) when a key block raises the maximum (the online softmax). It
// saves only the output O, the final shift m and l; the backward recomputes each tile's p = exp(s −
// m) / l — the same values the forward normalised by — and, with D_i = dO_i · O_i (which equals Σ_j
// p_ij dP_ij), needs one pass over the keys per query block. A problem of a single tile (MapTR's
// 1000 joint queries, the decoupled attentions) keeps its p instead: at most one tile of memory, no
// second score product.
#include <ATen/ATen.h>
#include <ATen/record_function.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <limits>

#include "ops/batched_gemm.h"
#include "ops/bernoulli.h"
#include "ops/chunked_attention.h"
#include "ops/detail/attention_tile.h"
#include "ops/detail/kernels.h"

namespace dtcl::ops::detail {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

/// Tile sizes of one problem.
struct Tiling {
  int64_t queries, keys;
};

Tiling choose_tiling(const at::Tensor& q, int64_t Sk, int64_t queries, int64_t keys) {
  const int64_t BH = q.size(0), Sq = q.size(1);
  Tiling t{};
  t.keys = std::min(Sk, keys > 0 ? keys : kAttentionKeyBlock);
  const int64_t per_row = BH * t.keys * static_cast<int64_t>(q.element_size());
  t.queries =
      std::min(Sq, queries > 0 ? queries : std::max<int64_t>(1, kAttentionBlockBytes / per_row));
  return t;
}

/// The tile [r0, r0 + n) × [c0, c0 + kb) of a [S_q, S_k] or [BH, S_q, S_k]
/// bool tensor, shaped to broadcast against [BH, n, kb]; undefined stays so.
at::Tensor tile_of(const at::Tensor& mask, int64_t r0, int64_t n, int64_t c0, int64_t kb) {
  if (!mask.defined()) return {};
  if (mask.dim() == 2) return mask.narrow(0, r0, n).narrow(1, c0, kb).unsqueeze(0);
  return mask.narrow(1, r0, n).narrow(2, c0, kb);
}

/// Scores of one tile, s = q_blk · k_blkᵀ, −∞ where blocked. [BH, n, kb].
at::Tensor tile_scores(const at::Tensor& q_blk, const at::Tensor& k_blk,
                       const at::Tensor& blocked) {
  at::Tensor s = batched_matmul(q_blk, false, k_blk, true);
  if (blocked.defined()) s.masked_fill_(blocked, kNegInf);
  return s;
}

/// A tile view of a mask (tile_of) for the fused passes; none if undefined.
TileMask tile_mask(const at::Tensor& t) {
  TileMask m;
  if (!t.defined()) return m;
  TORCH_INTERNAL_ASSERT(t.dim() == 3 && t.stride(2) == 1, "tile_mask: expected unit inner stride");
  m.data = t.data_ptr();
  m.is_bool = t.scalar_type() == at::kBool;
  m.stride_b = t.size(0) == 1 ? 0 : t.stride(0);
  m.stride_r = t.stride(1);
  return m;
}

/// The masks of one call, passed to the autograd function as one non-tensor
/// argument (either may be undefined, which tensor arguments may not be).
struct AttentionMasks {
  at::Tensor blocked;  ///< bool [S_q, S_k] or [BH, S_q, S_k], true = masked
  at::Tensor keep;     ///< [BH, S_q, S_k] dropout keep mask, 0 / 1 (bool or float)
};

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

struct ChunkedAttentionFunction : torch::autograd::Function<ChunkedAttentionFunction> {
  /// scale = 1 / (1 − p) of the dropout (used with masks.keep).
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& q_in, const at::Tensor& k_in,
                            const at::Tensor& v_in, const AttentionMasks& masks, double scale,
                            int64_t block_queries, int64_t block_keys, bool needs_grad) {
    const at::Tensor &blocked = masks.blocked, &keep = masks.keep;
    const at::Tensor q = q_in.contiguous(), k = k_in.contiguous(), v = v_in.contiguous();
    const int64_t BH = q.size(0), Sq = q.size(1), Sk = k.size(1), Dv = v.size(2);
    const Tiling t = choose_tiling(q, Sk, block_queries, block_keys);
    // A problem of one tile keeps its probabilities (one tile of memory at
    // most) instead of recomputing them in backward: the same values, since
    // the recomputation repeats the forward's operations bit for bit.
    const bool one_tile = needs_grad && t.queries == Sq && t.keys == Sk;
    // float runs the fused tile passes; other dtypes the ATen composition.
    const bool fused = q.scalar_type() == at::kFloat;
    at::Tensor probs;
    at::Tensor out = at::empty({BH, Sq, Dv}, q.options());
    at::Tensor shift_all = at::empty({BH, Sq, 1}, q.options());
    at::Tensor sum_all = at::empty({BH, Sq, 1}, q.options());
    for (int64_t r0 = 0; r0 < Sq; r0 += t.queries) {
      const int64_t n = std::min(t.queries, Sq - r0);
      const at::Tensor q_blk = q.narrow(1, r0, n);
      at::Tensor m = at::full({BH, n, 1}, kNegInf, q.options());
      at::Tensor shift, l = at::zeros({BH, n, 1}, q.options());
      at::Tensor acc = at::zeros({BH, n, Dv}, q.options());
      for (int64_t c0 = 0; c0 < Sk; c0 += t.keys) {
        const int64_t kb = std::min(t.keys, Sk - c0);
        const at::Tensor k_blk = k.narrow(1, c0, kb), v_blk = v.narrow(1, c0, kb);
        // Float fuses two pairs of the ATen passes (attention_tile.h): the
        // mask with the row maximum, and the probabilities with the dropout;
        // bit for bit the same values.
        at::Tensor s, row_max;
        if (fused) {
          s = batched_matmul(q_blk, false, k_blk, true).contiguous();
          row_max = at::empty({BH, n, 1}, q.options());
          mask_and_row_max(s.data_ptr<float>(), BH, n, kb,
                           tile_mask(tile_of(blocked, r0, n, c0, kb)), row_max.data_ptr<float>());
        } else {
          s = tile_scores(q_blk, k_blk, tile_of(blocked, r0, n, c0, kb));
          row_max = std::get<0>(s.max(-1, /*keepdim=*/true));
        }
        const at::Tensor m_new = at::maximum(m, row_max);
        // Rows with every key so far blocked keep m = −∞; shifting them by 0
        // makes their exp 0 instead of exp(−∞ + ∞) = NaN.
        shift = m_new.masked_fill(m_new == kNegInf, 0.0);
        const at::Tensor alpha = (m - shift).exp_();  // 0 on the first block
        s.sub_(shift).exp_();
        l.mul_(alpha).add_(s.sum(-1, /*keepdim=*/true));
        if (fused) {
          if (one_tile) probs = at::empty_like(s);
          normalise_and_drop(s.data_ptr<float>(), BH, n, kb, l.data_ptr<float>(),
                             tile_mask(tile_of(keep, r0, n, c0, kb)),
                             one_tile ? probs.data_ptr<float>() : nullptr);
        } else {
          if (one_tile) probs = s / l;
          if (keep.defined()) s.mul_(tile_of(keep, r0, n, c0, kb));
        }
        acc.mul_(alpha);
        batched_gemm(acc, s, false, v_blk, false, 1.0);
        m = m_new;
      }
      at::Tensor o = acc.div_(l);
      if (keep.defined()) o.mul_(scale);
      out.narrow(1, r0, n).copy_(o);
      shift_all.narrow(1, r0, n).copy_(shift);
      sum_all.narrow(1, r0, n).copy_(l);
    }
    ctx->save_for_backward({q, k, v, out, shift_all, sum_all});
    ctx->saved_data["blocked"] = blocked;
    ctx->saved_data["keep"] = keep;
    ctx->saved_data["probs"] = probs;
    ctx->saved_data["scale"] = scale;
    ctx->saved_data["block_queries"] = t.queries;
    ctx->saved_data["block_keys"] = t.keys;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor &q = saved[0], &k = saved[1], &v = saved[2], &out = saved[3];
    const at::Tensor &shift_all = saved[4], &sum_all = saved[5];
    const at::Tensor blocked = ctx->saved_data["blocked"].toTensor();
    const at::Tensor keep = ctx->saved_data["keep"].toTensor();
    const at::Tensor probs = ctx->saved_data["probs"].toTensor();
    const double scale = ctx->saved_data["scale"].toDouble();
    const int64_t tq = ctx->saved_data["block_queries"].toInt();
    const int64_t tk = ctx->saved_data["block_keys"].toInt();
    const at::Tensor g = grad_outputs[0].contiguous();
    const int64_t BH = q.size(0), Sq = q.size(1), Sk = k.size(1);
    const bool fused = q.scalar_type() == at::kFloat;
    at::Tensor dq = at::empty_like(q), dk = at::zeros_like(k), dv = at::zeros_like(v);
    for (int64_t r0 = 0; r0 < Sq; r0 += tq) {
      const int64_t n = std::min(tq, Sq - r0);
      const at::Tensor q_blk = q.narrow(1, r0, n), g_blk = g.narrow(1, r0, n);
      const at::Tensor shift = shift_all.narrow(1, r0, n), l = sum_all.narrow(1, r0, n);
      // D_i = dO_i · O_i = Σ_j p_ij dP_ij, the softmax backward's row term.
      const at::Tensor d = (g_blk * out.narrow(1, r0, n)).sum(-1, /*keepdim=*/true).contiguous();
      at::Tensor dq_blk = dq.narrow(1, r0, n).zero_();
      for (int64_t c0 = 0; c0 < Sk; c0 += tk) {
        const int64_t kb = std::min(tk, Sk - c0);
        const at::Tensor k_blk = k.narrow(1, c0, kb), v_blk = v.narrow(1, c0, kb);
        at::Tensor p = probs;  // the softmax probabilities
        if (!p.defined()) {
          p = tile_scores(q_blk, k_blk, tile_of(blocked, r0, n, c0, kb));
          p.sub_(shift).exp_().div_(l);
        }
        const at::Tensor keep_blk = tile_of(keep, r0, n, c0, kb);
        at::Tensor dv_blk = dv.narrow(1, c0, kb), dk_blk = dk.narrow(1, c0, kb);
        // Dropped weights pd = p · keep · scale feed the value product.
        at::Tensor pd = p;
        if (keep.defined() && fused) {
          pd = at::empty_like(p);
          dropped_probs(p.data_ptr<float>(), tile_mask(keep_blk), static_cast<float>(scale), BH, n,
                        kb, pd.data_ptr<float>());
        } else if (keep.defined()) {
          pd = p * keep_blk * scale;
        }
        batched_gemm(dv_blk, pd, true, g_blk, false, 1.0);
        // ds = p ⊙ (dP − D), dP with the dropout folded in.
        at::Tensor ds = batched_matmul(g_blk, false, v_blk, true);
        if (fused) {
          ds = ds.contiguous();
          softmax_grad_tile(ds.data_ptr<float>(), p.data_ptr<float>(), d.data_ptr<float>(),
                            tile_mask(keep_blk), static_cast<float>(scale), BH, n, kb);
        } else {
          if (keep.defined()) ds.mul_(keep_blk).mul_(scale);
          ds.sub_(d).mul_(p);
        }
        batched_gemm(dq_blk, ds, false, k_blk, false, 1.0);
        batched_gemm(dk_blk, ds, true, q_blk, false, 1.0);
      }
    }
    return {dq, dk, dv, at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

/// The split s of a shared [S, S] mask that blocks exactly the pairs across
/// two groups, [0, s) and [s, S) (models::hybrid_attention_mask: one-to-one
/// and one-to-many queries), or 0 for any other mask.
int64_t two_group_split(const at::Tensor& blocked, int64_t Sq, int64_t Sk) {
  if (!blocked.defined() || blocked.dim() != 2 || Sq != Sk || Sq < 2) return 0;
  // Row 0 sees exactly its own group, [0, s).
  const int64_t s = Sq - blocked[0].sum().item<int64_t>();
  if (s <= 0 || s >= Sq) return 0;
  // The four blocks read in place: nothing blocked on the diagonal, all
  // blocked off it (no [S, S] pattern is built to compare with).
  const auto block = [&](int64_t r0, int64_t c0) {
    return blocked.narrow(0, r0, r0 == 0 ? s : Sq - s).narrow(1, c0, c0 == 0 ? s : Sq - s);
  };
  const bool diagonal_open = !block(0, 0).any().item<bool>() && !block(s, s).any().item<bool>();
  const bool off_blocked = block(0, s).all().item<bool>() && block(s, 0).all().item<bool>();
  return diagonal_open && off_blocked ? s : 0;
}

}  // namespace

at::Tensor chunked_attention_fast(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                                  const at::Tensor& blocked, double dropout_p,
                                  int64_t block_queries, int64_t block_keys) {
  RECORD_FUNCTION("dtcl::chunked_attention", std::vector<c10::IValue>({q, k, v}));
  const int64_t BH = q.size(0), Sq = q.size(1), Sk = k.size(1);
  if (BH == 0 || Sq == 0 || Sk == 0) {
    // Nothing to tile: the (empty or zero) result of the plain formula.
    return at::bmm(at::softmax(at::bmm(q, k.transpose(1, 2)), -1), v);
  }
  // The fused passes read the mask rows with unit stride.
  AttentionMasks masks{blocked.defined() ? blocked.contiguous() : blocked, {}};
  double scale = 1.0;
  if (dropout_p > 0) {
    // The draws of at::dropout's noise.bernoulli_(1 − p) over the same shape.
    // A mask of one tile's size at most is drawn as float 0 / 1 (the same
    // draws): the tile products read it without a bool → float conversion
    // per use; larger ones stay bool (1 byte per weight).
    const bool small = BH * Sq * Sk * q.element_size() <= kAttentionBlockBytes;
    masks.keep = at::empty({BH, Sq, Sk}, q.options().dtype(small ? q.scalar_type() : at::kBool));
    bernoulli_fill(masks.keep, 1 - dropout_p);
    scale = 1.0 / (1.0 - dropout_p);
  }
  // Inference and the history frames (no graph) keep nothing for backward.
  const bool needs_grad =
      at::GradMode::is_enabled() && (q.requires_grad() || k.requires_grad() || v.requires_grad());
  const int64_t split = two_group_split(masks.blocked, Sq, Sk);
  if (split == 0) {
    return ChunkedAttentionFunction::apply(q, k, v, masks, scale, block_queries, block_keys,
                                           needs_grad);
  }
  // Two groups that attend only within themselves: each diagonal block is
  // an unmasked attention of its own (the blocked pairs' weights are exact
  // zeros in the masked formula), with its block of the full keep mask,
  // which was drawn over [BH, S, S] as at::dropout draws it.
  std::vector<at::Tensor> outs;
  for (const auto& [a, n] : {std::pair<int64_t, int64_t>{0, split}, {split, Sq - split}}) {
    const AttentionMasks group{
        {}, masks.keep.defined() ? masks.keep.narrow(1, a, n).narrow(2, a, n) : at::Tensor()};
    outs.push_back(ChunkedAttentionFunction::apply(q.narrow(1, a, n), k.narrow(1, a, n),
                                                   v.narrow(1, a, n), group, scale, block_queries,
                                                   block_keys, needs_grad));
  }
  return at::cat(outs, 1);
}

}  // namespace dtcl::ops::detail
