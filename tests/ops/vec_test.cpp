// The kernels' small dense loops (ops/detail/vec.h): weighted_rows keeps its
// partial sums in registers but must round exactly like zeroing the output
// and adding the taps one axpy at a time, which is what fixes the
// deformable-attention forward's bits.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "ops/detail/vec.h"

namespace dtcl::ops::detail {
namespace {

template <typename T>
void expect_weighted_rows_equal_axpy_loop(int64_t taps, int64_t n) {
  std::mt19937 rng(static_cast<unsigned>(taps * 131 + n));
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::vector<T>> rows(static_cast<size_t>(taps), std::vector<T>(n + 3));
  std::vector<const T*> x;
  std::vector<T> a;
  for (auto& r : rows) {
    for (auto& v : r) v = static_cast<T>(normal(rng));
    x.push_back(r.data() + 3);  // rows need not be aligned
    a.push_back(static_cast<T>(normal(rng)));
  }
  std::vector<T> ref(static_cast<size_t>(n), T(0)), out(static_cast<size_t>(n), T(-7));
  for (int64_t t = 0; t < taps; ++t) axpy<T>(a[t], x[t], ref.data(), n);
  weighted_rows<T>(a.data(), x.data(), taps, out.data(), n);
  EXPECT_EQ(std::memcmp(ref.data(), out.data(), sizeof(T) * static_cast<size_t>(n)), 0)
      << "taps " << taps << ", n " << n;
}

TEST(KernelVec, WeightedRowsRoundsLikeTheAxpyLoop) {
  for (const int64_t taps : {0, 1, 3, 16, 64}) {
    for (const int64_t n : {1, 5, 8, 13, 16, 32, 33}) {
      expect_weighted_rows_equal_axpy_loop<float>(taps, n);
      expect_weighted_rows_equal_axpy_loop<double>(taps, n);
    }
  }
}

TEST(KernelVec, WeightedRowsOfNoTapsIsZero) {
  std::vector<float> out(9, 5.0f);
  weighted_rows<float>(nullptr, nullptr, 0, out.data(), 9);
  for (float v : out) EXPECT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace dtcl::ops::detail
