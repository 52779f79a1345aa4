// Summation with numpy's exact arithmetic, so Chamfer distances and APs agree
// with MapTR's numpy code to the last bit.
//
// numpy reduces a contiguous float array with `pairwise_sum`: fewer than 8
// values are added left to right; up to 128 values use 8 interleaved
// accumulators combined as ((r0+r1)+(r2+r3))+((r4+r5)+(r6+r7)) and then the
// leftover tail added in order; larger arrays are split in two halves (the
// first a multiple of 8 long) and the halves' sums added. The reduction starts
// from the identity 0.
//
//   double mean = dtcl::eval::numpy_mean(values, n);   // == np.mean(values)
#pragma once

#include <cstddef>

namespace dtcl::eval {

/// numpy's `pairwise_sum` of `a[0..n)` in the arithmetic of T (double or float).
template <typename T>
T numpy_pairwise_sum(const T* a, std::size_t n) {
  if (n < 8) {
    T res = 0;
    for (std::size_t i = 0; i < n; ++i) res += a[i];
    return res;
  }
  if (n <= 128) {
    T r[8];
    for (int j = 0; j < 8; ++j) r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - (n % 8); i += 8) {
      for (int j = 0; j < 8; ++j) r[j] += a[i + static_cast<std::size_t>(j)];
    }
    T res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
  }
  std::size_t n2 = n / 2;
  n2 -= n2 % 8;
  return numpy_pairwise_sum(a, n2) + numpy_pairwise_sum(a + n2, n - n2);
}

/// `np.sum(a)` of a contiguous 1-D array: identity 0 plus the pairwise sum.
template <typename T>
T numpy_sum(const T* a, std::size_t n) {
  return static_cast<T>(0) + numpy_pairwise_sum(a, n);
}

/// `np.mean(a)`: the sum divided by the count (in T).
template <typename T>
T numpy_mean(const T* a, std::size_t n) {
  return numpy_sum(a, n) / static_cast<T>(n);
}

}  // namespace dtcl::eval
