// Internal: the fused elementwise passes over one float tile of
// chunked_attention's fast kernel (ops/attention_tile_cpu.cpp). Each pass
// walks a tile's rows once, in cache, where the ATen ops it replaces
// (masked_fill + max; div + mul; mul + mul + sub + mul in backward) each
// read and write the whole tile. They do the same float operations, so the
// results are bit for bit those of the ATen composition; exp and the row sum
// stay ATen's own. Not part of the layer's API.
#pragma once

#include <cstdint>

namespace dtcl::ops::detail {

/// A bool or float 0 / 1 mask over a tile [BH, n, kb] with unit stride
/// along kb; stride_b = 0 broadcasts one [n, kb] mask over BH. data == nullptr
/// means no mask.
struct TileMask {
  const void* data = nullptr;
  bool is_bool = true;
  int64_t stride_b = 0, stride_r = 0;
};

/// s[b, i, j] = −∞ where blocked; row_max[b, i] = max_j s[b, i, j] (NaN if
/// the row holds a NaN, as ATen's max). s is [BH, n, kb] contiguous.
void mask_and_row_max(float* s, int64_t bh, int64_t n, int64_t kb, const TileMask& blocked,
                      float* row_max);

/// probs = s / l (if probs is not null; l has one entry per row) and then
/// s = s · keep (if keep has data), in one pass; the same rounding as ATen's
/// s / l and s.mul_(keep).
void normalise_and_drop(float* s, int64_t bh, int64_t n, int64_t kb, const float* l,
                        const TileMask& keep, float* probs);

/// out = p · keep · scale (keep 0 / 1), the dropped weights of a tile; the
/// same rounding as ATen's p * keep * scale. All three [BH, n, kb].
void dropped_probs(const float* p, const TileMask& keep, float scale, int64_t bh, int64_t n,
                   int64_t kb, float* out);

/// dp = (dp · keep · scale − d) · p in place (keep absent: (dp − d) · p), the
/// softmax backward's p ⊙ (dP − D) with the dropout folded in; d has one
/// entry per row. The same rounding as ATen's op-by-op composition.
void softmax_grad_tile(float* dp, const float* p, const float* d, const TileMask& keep, float scale,
                       int64_t bh, int64_t n, int64_t kb);

}  // namespace dtcl::ops::detail
