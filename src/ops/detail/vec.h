// Internal: the small dense loops the kernels share, written so that GCC
// vectorises them at -O3 without -ffast-math (restrict pointers; the dot
// product keeps 8 independent partial sums, which fixes its summation order).
#pragma once

#include <cstdint>

namespace dtcl::ops::detail {

/// Σ x[i]·y[i] over n elements.
template <typename T>
inline T dot(const T* __restrict__ x, const T* __restrict__ y, int64_t n) {
  T acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int64_t i = 0;
  for (; i + 8 <= n; i += 8) {
    for (int k = 0; k < 8; ++k) acc[k] += x[i + k] * y[i + k];
  }
  T s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
  for (; i < n; ++i) s += x[i] * y[i];
  return s;
}

/// y[i] += a·x[i] over n elements; x and y must not overlap.
template <typename T>
inline void axpy(T a, const T* __restrict__ x, T* __restrict__ y, int64_t n) {
  for (int64_t i = 0; i < n; ++i) y[i] += a * x[i];
}

/// out[d] = Σ_t a[t]·x[t][d] for d < n, the taps t summed in order from 0 —
/// the same roundings as zeroing out and calling axpy(a[t], x[t], out, n)
/// tap by tap, but the partial sums stay in registers (8 lanes at a time)
/// instead of going through memory once per tap.
template <typename T>
inline void weighted_rows(const T* a, const T* const* x, int64_t taps, T* __restrict__ out,
                          int64_t n) {
  int64_t d = 0;
  for (; d + 8 <= n; d += 8) {
    T acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (int64_t t = 0; t < taps; ++t) {
      const T* __restrict__ xt = x[t] + d;
      const T at = a[t];
      for (int k = 0; k < 8; ++k) acc[k] += at * xt[k];
    }
    for (int k = 0; k < 8; ++k) out[d + k] = acc[k];
  }
  for (; d < n; ++d) {
    T acc = 0;
    for (int64_t t = 0; t < taps; ++t) acc += a[t] * x[t][d];
    out[d] = acc;
  }
}

/// Hints the cache lines of [p, p + bytes) into the cache ahead of a random
/// access (for_write: the lines will be written).
inline void prefetch_bytes(const void* p, int64_t bytes, bool for_write) {
  const char* c = static_cast<const char*>(p);
  for (int64_t off = 0; off < bytes; off += 64) {
    if (for_write) {
      __builtin_prefetch(c + off, 1, 3);
    } else {
      __builtin_prefetch(c + off, 0, 3);
    }
  }
}

}  // namespace dtcl::ops::detail
