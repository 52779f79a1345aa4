// batched_gemm: the per-matrix BLAS kernel against a product summed in double
// by hand for every transpose combination, strided output views (the
// attention tiles write into narrows), beta 0 ignoring old values (NaN), the
// dtype fallback, and the shape error.
#include <gtest/gtest.h>

#include <ATen/ATen.h>

#include <cmath>
#include <string>

#include "ops/batched_gemm.h"

namespace dtcl::ops {
namespace {

/// Σ_k op(a)[i][m][k] · op(b)[i][k][p] in double: the value both paths round.
at::Tensor product_in_double(const at::Tensor& a, bool ta, const at::Tensor& b, bool tb) {
  const at::Tensor A = (ta ? a.transpose(1, 2) : a).to(at::kDouble);
  const at::Tensor B = (tb ? b.transpose(1, 2) : b).to(at::kDouble);
  return (A.unsqueeze(3) * B.unsqueeze(1)).sum(2);  // [N, M, K, 1] · [N, 1, K, P]
}

struct GemmCase {
  bool ta, tb;
};

class BatchedGemmTest : public ::testing::TestWithParam<GemmCase> {};

TEST_P(BatchedGemmTest, FastAndReferenceMatchTheProduct) {
  const auto [ta, tb] = GetParam();
  at::manual_seed(3);
  const int64_t N = 5, M = 7, K = 33, P = 6;
  const at::Tensor a = ta ? at::randn({N, K, M}) : at::randn({N, M, K});
  const at::Tensor b = tb ? at::randn({N, P, K}) : at::randn({N, K, P});
  const at::Tensor c0 = at::randn({N, M, P});
  const at::Tensor want = product_in_double(a, ta, b, tb);
  for (const KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    SCOPED_TRACE(to_string(impl));
    EXPECT_TRUE(at::allclose(batched_matmul(a, ta, b, tb, impl).to(at::kDouble), want, 1e-5, 1e-5));
    at::Tensor c = c0.clone();
    batched_gemm(c, a, ta, b, tb, 1.0, impl);
    EXPECT_TRUE(at::allclose(c.to(at::kDouble), want + c0.to(at::kDouble), 1e-5, 1e-5));
  }
}

INSTANTIATE_TEST_SUITE_P(Transposes, BatchedGemmTest,
                         ::testing::Values(GemmCase{false, false}, GemmCase{false, true},
                                           GemmCase{true, false}, GemmCase{true, true}));

TEST(BatchedGemm, WritesIntoARowStridedViewAndLeavesTheRest) {
  at::manual_seed(4);
  const at::Tensor a = at::randn({3, 4, 8}), b = at::randn({3, 8, 5});
  at::Tensor big = at::full({3, 10, 5}, 7.0f);
  at::Tensor view = big.narrow(1, 2, 4);  // rows 2..5 of each matrix
  batched_gemm(view, a, false, b, false, 0.0, KernelImpl::kFast);
  EXPECT_TRUE(
      at::allclose(view.to(at::kDouble), product_in_double(a, false, b, false), 1e-5, 1e-5));
  EXPECT_TRUE(big.narrow(1, 0, 2).eq(7.0f).all().item<bool>());
  EXPECT_TRUE(big.narrow(1, 6, 4).eq(7.0f).all().item<bool>());
}

TEST(BatchedGemm, BetaZeroIgnoresOldValuesAndNonContiguousInputsWork) {
  at::manual_seed(5);
  const at::Tensor a = at::randn({2, 6, 3}).transpose(1, 2);  // [2, 3, 6], last dim strided
  const at::Tensor b = at::randn({2, 6, 4});
  at::Tensor c = at::full({2, 3, 4}, std::nanf(""));
  batched_gemm(c, a, false, b, false, 0.0, KernelImpl::kFast);
  EXPECT_FALSE(c.isnan().any().item<bool>());
  EXPECT_TRUE(at::allclose(c.to(at::kDouble), product_in_double(a, false, b, false), 1e-5, 1e-5));
}

TEST(BatchedGemm, DoubleRunsTheReferenceAndEmptyBatchesAreFine) {
  const at::Tensor a = at::randn({2, 3, 4}, at::kDouble), b = at::randn({2, 4, 2}, at::kDouble);
  EXPECT_TRUE(at::allclose(batched_matmul(a, false, b, false, KernelImpl::kFast),
                           product_in_double(a, false, b, false), 1e-12, 1e-12));
  EXPECT_EQ(batched_matmul(at::randn({0, 3, 4}), false, at::randn({0, 4, 2}), false).sizes(),
            at::IntArrayRef({0, 3, 2}));
}

TEST(BatchedGemm, ShapesThatDoNotChainAreNamed) {
  at::Tensor c = at::empty({2, 3, 5});
  try {
    batched_gemm(c, at::randn({2, 3, 4}), false, at::randn({2, 5, 4}), false, 0.0);
    FAIL() << "expected an error";
  } catch (const c10::Error& e) {
    const std::string msg = e.what_without_backtrace();
    EXPECT_NE(msg.find("batched_gemm: shapes do not chain: c [2, 3, 5], a [2, 3, 4], b [2, 5, 4]"),
              std::string::npos)
        << msg;
  }
}

}  // namespace
}  // namespace dtcl::ops
