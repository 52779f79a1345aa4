// The fused tile passes of chunked_attention's fast kernel
// (ops/detail/attention_tile.h): an AVX2 version (8 floats at a time) and a
// portable scalar version of each row function, picked per call; rows go to the intra-op
// threads. Every pass does the float operations of the ATen ops it replaces
// in the same order (this file is compiled with -ffp-contract=off), so the
// results are bit for bit theirs; a NaN score makes its row's maximum NaN, as
// ATen's max does.
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/cpu_features.h"
#include "ops/detail/attention_tile.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace dtcl::ops::detail {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int64_t kRowGrain = 64;

/// The mask row advanced by j elements.
inline const void* mask_at(const void* row, bool is_bool, int64_t j) {
  return is_bool ? static_cast<const void*>(static_cast<const bool*>(row) + j)
                 : static_cast<const void*>(static_cast<const float*>(row) + j);
}

/// The mask row (b, i) of a tile, or nullptr without a mask.
inline const void* mask_row(const TileMask& m, int64_t b, int64_t i) {
  return m.data == nullptr ? nullptr : mask_at(m.data, m.is_bool, b * m.stride_b + i * m.stride_r);
}

/// keep[j] as 0 / 1 of a bool or float mask row.
inline float mask_value(const void* row, bool is_bool, int64_t j) {
  return is_bool ? (static_cast<const bool*>(row)[j] ? 1.0f : 0.0f)
                 : static_cast<const float*>(row)[j];
}

inline bool mask_set(const void* row, bool is_bool, int64_t j) {
  return mask_value(row, is_bool, j) != 0.0f;
}

// ---- portable version ------------------------------------------------------

void row_max_scalar(float* s, int64_t kb, const void* blk, bool blk_bool, float* row_max) {
  float mx = -kInf;
  bool nan = false;
  for (int64_t j = 0; j < kb; ++j) {
    if (blk != nullptr && mask_set(blk, blk_bool, j)) s[j] = -kInf;
    nan |= std::isnan(s[j]);
    mx = std::max(mx, s[j]);
  }
  *row_max = nan ? std::numeric_limits<float>::quiet_NaN() : mx;
}

void normalise_row_scalar(float* s, int64_t kb, float l, const void* keep, bool keep_bool,
                          float* probs) {
  for (int64_t j = 0; j < kb; ++j) {
    if (probs != nullptr) probs[j] = s[j] / l;
    if (keep != nullptr) s[j] *= mask_value(keep, keep_bool, j);
  }
}

void dropped_row_scalar(const float* p, const void* keep, bool keep_bool, float scale, int64_t kb,
                        float* out) {
  for (int64_t j = 0; j < kb; ++j) out[j] = p[j] * mask_value(keep, keep_bool, j) * scale;
}

void grad_row_scalar(float* dp, const float* p, float d, const void* keep, bool keep_bool,
                     float scale, int64_t kb) {
  if (keep != nullptr) {
    for (int64_t j = 0; j < kb; ++j)
      dp[j] = (dp[j] * mask_value(keep, keep_bool, j) * scale - d) * p[j];
  } else {
    for (int64_t j = 0; j < kb; ++j) dp[j] = (dp[j] - d) * p[j];
  }
}

// ---- AVX2 version ------------------------------------------------------------

#if defined(__x86_64__)
#define DTCL_AVX2 __attribute__((target("avx2,fma")))

/// 8 mask values of a row from j as 0 / 1 floats.
DTCL_AVX2 inline __m256 load_mask(const void* row, bool is_bool, int64_t j) {
  if (!is_bool) return _mm256_loadu_ps(static_cast<const float*>(row) + j);
  const __m128i bytes =
      _mm_loadl_epi64(reinterpret_cast<const __m128i*>(static_cast<const uint8_t*>(row) + j));
  return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));  // bool bytes are 0 / 1
}

DTCL_AVX2 inline float hmax(__m256 v) {
  __m128 s = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_max_ps(s, _mm_movehl_ps(s, s));
  s = _mm_max_ss(s, _mm_movehdup_ps(s));
  return _mm_cvtss_f32(s);
}

DTCL_AVX2 void row_max_avx2(float* s, int64_t kb, const void* blk, bool blk_bool, float* row_max) {
  const __m256 neg_inf = _mm256_set1_ps(-kInf);
  const int64_t kv = kb / 8 * 8;
  __m256 vmax = neg_inf, vnan = _mm256_setzero_ps();
  for (int64_t j = 0; j < kv; j += 8) {
    __m256 x = _mm256_loadu_ps(s + j);
    if (blk != nullptr) {
      const __m256 set =
          _mm256_cmp_ps(load_mask(blk, blk_bool, j), _mm256_setzero_ps(), _CMP_NEQ_OQ);
      x = _mm256_blendv_ps(x, neg_inf, set);
      _mm256_storeu_ps(s + j, x);
    }
    vnan = _mm256_or_ps(vnan, _mm256_cmp_ps(x, x, _CMP_UNORD_Q));
    vmax = _mm256_max_ps(vmax, x);
  }
  float tail;
  row_max_scalar(s + kv, kb - kv, blk == nullptr ? nullptr : mask_at(blk, blk_bool, kv), blk_bool,
                 &tail);
  *row_max = _mm256_movemask_ps(vnan) != 0 || std::isnan(tail)
                 ? std::numeric_limits<float>::quiet_NaN()
                 : std::max(hmax(vmax), tail);
}

DTCL_AVX2 void normalise_row_avx2(float* s, int64_t kb, float l, const void* keep, bool keep_bool,
                                  float* probs) {
  const int64_t kv = kb / 8 * 8;
  const __m256 vl = _mm256_set1_ps(l);
  for (int64_t j = 0; j < kv; j += 8) {
    const __m256 e = _mm256_loadu_ps(s + j);
    if (probs != nullptr) _mm256_storeu_ps(probs + j, _mm256_div_ps(e, vl));
    if (keep != nullptr) _mm256_storeu_ps(s + j, _mm256_mul_ps(e, load_mask(keep, keep_bool, j)));
  }
  normalise_row_scalar(s + kv, kb - kv, l, keep == nullptr ? nullptr : mask_at(keep, keep_bool, kv),
                       keep_bool, probs == nullptr ? nullptr : probs + kv);
}

DTCL_AVX2 void dropped_row_avx2(const float* p, const void* keep, bool keep_bool, float scale,
                                int64_t kb, float* out) {
  const int64_t kv = kb / 8 * 8;
  const __m256 vs = _mm256_set1_ps(scale);
  for (int64_t j = 0; j < kv; j += 8) {
    const __m256 x = _mm256_mul_ps(_mm256_loadu_ps(p + j), load_mask(keep, keep_bool, j));
    _mm256_storeu_ps(out + j, _mm256_mul_ps(x, vs));
  }
  dropped_row_scalar(p + kv, mask_at(keep, keep_bool, kv), keep_bool, scale, kb - kv, out + kv);
}

DTCL_AVX2 void grad_row_avx2(float* dp, const float* p, float d, const void* keep, bool keep_bool,
                             float scale, int64_t kb) {
  const int64_t kv = kb / 8 * 8;
  const __m256 vs = _mm256_set1_ps(scale), vd = _mm256_set1_ps(d);
  for (int64_t j = 0; j < kv; j += 8) {
    __m256 x = _mm256_loadu_ps(dp + j);
    if (keep != nullptr) x = _mm256_mul_ps(_mm256_mul_ps(x, load_mask(keep, keep_bool, j)), vs);
    _mm256_storeu_ps(dp + j, _mm256_mul_ps(_mm256_sub_ps(x, vd), _mm256_loadu_ps(p + j)));
  }
  grad_row_scalar(dp + kv, p + kv, d, keep == nullptr ? nullptr : mask_at(keep, keep_bool, kv),
                  keep_bool, scale, kb - kv);
}
#endif

// The row function `name`'s AVX2 copy where the CPU has AVX2 + FMA, else its
// portable one (both have one signature).
#if defined(__x86_64__)
#define DTCL_ROW_FN(name) (cpu_has_avx2_fma() ? name##_avx2 : name##_scalar)
#else
#define DTCL_ROW_FN(name) (name##_scalar)
#endif

/// Runs f(b, i, row) for every row of a [bh, n, ·] tile on the intra-op threads.
template <typename F>
void for_rows(int64_t bh, int64_t n, F f) {
  at::parallel_for(0, bh * n, kRowGrain, [&](int64_t begin, int64_t end) {
    for (int64_t row = begin; row < end; ++row) f(row / n, row % n, row);
  });
}

}  // namespace

void mask_and_row_max(float* s, int64_t bh, int64_t n, int64_t kb, const TileMask& blocked,
                      float* row_max) {
  const auto row_fn = DTCL_ROW_FN(row_max);
  for_rows(bh, n, [&](int64_t b, int64_t i, int64_t row) {
    row_fn(s + row * kb, kb, mask_row(blocked, b, i), blocked.is_bool, row_max + row);
  });
}

void normalise_and_drop(float* s, int64_t bh, int64_t n, int64_t kb, const float* l,
                        const TileMask& keep, float* probs) {
  const auto row_fn = DTCL_ROW_FN(normalise_row);
  for_rows(bh, n, [&](int64_t b, int64_t i, int64_t row) {
    row_fn(s + row * kb, kb, l[row], mask_row(keep, b, i), keep.is_bool,
           probs == nullptr ? nullptr : probs + row * kb);
  });
}

void dropped_probs(const float* p, const TileMask& keep, float scale, int64_t bh, int64_t n,
                   int64_t kb, float* out) {
  const auto row_fn = DTCL_ROW_FN(dropped_row);
  for_rows(bh, n, [&](int64_t b, int64_t i, int64_t row) {
    row_fn(p + row * kb, mask_row(keep, b, i), keep.is_bool, scale, kb, out + row * kb);
  });
}

void softmax_grad_tile(float* dp, const float* p, const float* d, const TileMask& keep, float scale,
                       int64_t bh, int64_t n, int64_t kb) {
  const auto row_fn = DTCL_ROW_FN(grad_row);
  for_rows(bh, n, [&](int64_t b, int64_t i, int64_t row) {
    row_fn(dp + row * kb, p + row * kb, d[row], mask_row(keep, b, i), keep.is_bool, scale, kb);
  });
}

}  // namespace dtcl::ops::detail
