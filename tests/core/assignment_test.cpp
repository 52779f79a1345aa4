#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "core/assignment/linear_assignment.h"
#include "core/error.h"
#include "test_paths.h"

namespace dtcl::assignment {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Minimum total cost over every way of assigning min(rows, cols) pairs,
// by enumerating injections of the shorter side into the longer side.
double brute_force(const std::vector<double>& c, int64_t rows, int64_t cols) {
  const bool by_rows = rows <= cols;
  const int64_t n = by_rows ? rows : cols;
  const int64_t m = by_rows ? cols : rows;
  std::vector<int64_t> perm(static_cast<size_t>(m));
  std::iota(perm.begin(), perm.end(), 0);
  double best = kInf;
  // Every permutation of the long side; its first n entries are an injection.
  do {
    double s = 0;
    for (int64_t i = 0; i < n; ++i) {
      const int64_t j = perm[static_cast<size_t>(i)];
      s += by_rows ? c[static_cast<size_t>(i * cols + j)] : c[static_cast<size_t>(j * cols + i)];
    }
    best = std::min(best, s);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

// The result is a valid assignment of min(rows, cols) pairs whose two maps
// agree and whose total equals the sum of its pairs.
void expect_consistent(const Assignment& a, const std::vector<double>& c, int64_t rows,
                       int64_t cols) {
  ASSERT_EQ(static_cast<int64_t>(a.row_to_col.size()), rows);
  ASSERT_EQ(static_cast<int64_t>(a.col_to_row.size()), cols);
  int64_t pairs = 0;
  double sum = 0;
  for (int64_t r = 0; r < rows; ++r) {
    const int64_t col = a.row_to_col[static_cast<size_t>(r)];
    if (col < 0) continue;
    ++pairs;
    EXPECT_EQ(a.col_to_row[static_cast<size_t>(col)], r);
    sum += c[static_cast<size_t>(r * cols + col)];
  }
  EXPECT_EQ(pairs, std::min(rows, cols));
  EXPECT_DOUBLE_EQ(sum, a.total_cost);
}

TEST(LinearAssignment, HeaderExample) {
  const std::vector<double> c = {4, 1, 3, 2, 0, 5};
  const auto a = solve(c, 2, 3);
  EXPECT_EQ(a.row_to_col, (std::vector<int64_t>{1, 0}));
  EXPECT_EQ(a.col_to_row, (std::vector<int64_t>{1, 0, -1}));
  EXPECT_DOUBLE_EQ(a.total_cost, 3.0);
}

TEST(LinearAssignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-5.0, 10.0);
  // Square and rectangular shapes in both orientations, up to 7 on a side.
  const std::vector<std::pair<int64_t, int64_t>> shapes = {
      {1, 1}, {2, 2}, {3, 3}, {5, 5}, {6, 6}, {7, 7}, {1, 5}, {5, 1},
      {2, 6}, {6, 2}, {3, 7}, {7, 3}, {4, 6}, {6, 4}, {5, 7}, {7, 5}};
  for (const auto& [rows, cols] : shapes) {
    for (int trial = 0; trial < 6; ++trial) {
      std::vector<double> c(static_cast<size_t>(rows * cols));
      for (auto& x : c) x = uni(rng);
      const auto a = solve(c, rows, cols);
      expect_consistent(a, c, rows, cols);
      EXPECT_NEAR(a.total_cost, brute_force(c, rows, cols), 1e-9)
          << rows << "x" << cols << " trial " << trial;
    }
  }
}

TEST(LinearAssignment, IntegerCostsWithManyTies) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> small(0, 2);
  for (int trial = 0; trial < 30; ++trial) {
    const int64_t rows = 3 + trial % 4, cols = 6 - trial % 3;
    std::vector<double> c(static_cast<size_t>(rows * cols));
    for (auto& x : c) x = small(rng);
    const auto a = solve(c, rows, cols);
    expect_consistent(a, c, rows, cols);
    EXPECT_DOUBLE_EQ(a.total_cost, brute_force(c, rows, cols));
  }
}

TEST(LinearAssignment, AllEqualCostsAssignsEveryShortSide) {
  const std::vector<double> c(12, 1.5);
  const auto a = solve(c, 4, 3);
  expect_consistent(a, c, 4, 3);
  EXPECT_DOUBLE_EQ(a.total_cost, 4.5);
  // Deterministic: same input, same answer.
  EXPECT_EQ(solve(c, 4, 3).row_to_col, a.row_to_col);
}

TEST(LinearAssignment, ForbiddenPairsAreAvoided) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const int64_t rows = 4, cols = 5;
    std::vector<double> c(static_cast<size_t>(rows * cols));
    for (auto& x : c) x = uni(rng) < 0.3 ? kInf : uni(rng);
    const double best = brute_force(c, rows, cols);
    if (std::isinf(best)) {
      DTCL_EXPECT_THROW_WITH(solve(c, rows, cols), "linear_assignment: cost matrix is infeasible");
      continue;
    }
    const auto a = solve(c, rows, cols);
    expect_consistent(a, c, rows, cols);
    EXPECT_NEAR(a.total_cost, best, 1e-12);
  }
}

TEST(LinearAssignment, InfeasibleAndInvalidInputsThrow) {
  // Row 1 can only take column 0, and so can row 0.
  const std::vector<double> c = {1, kInf, 2, kInf};
  DTCL_EXPECT_THROW_WITH(solve(c, 2, 2), "linear_assignment: cost matrix is infeasible");
  const std::vector<double> nan = {1, std::nan("")};
  DTCL_EXPECT_THROW_WITH(solve(nan, 1, 2),
                         "linear_assignment: expected finite or +inf costs, got nan at (0, 1)");
  const std::vector<double> neg = {-kInf};
  DTCL_EXPECT_THROW_WITH(solve(neg, 1, 1),
                         "linear_assignment: expected finite or +inf costs, got -inf at (0, 0)");
  DTCL_EXPECT_THROW_WITH(solve(std::vector<double>{1, 2}, 1, 3),
                         "linear_assignment: expected 3 costs, got 2");
}

TEST(LinearAssignment, EmptyProblems) {
  const auto a = solve(std::vector<double>{}, 0, 4);
  EXPECT_TRUE(a.row_to_col.empty());
  EXPECT_EQ(a.col_to_row, (std::vector<int64_t>(4, -1)));
  EXPECT_DOUBLE_EQ(a.total_cost, 0.0);
  const auto b = solve(std::vector<double>{}, 3, 0);
  EXPECT_EQ(b.row_to_col, (std::vector<int64_t>(3, -1)));
}

TEST(LinearAssignment, LargeRectangularAgreesWithSquarePadding) {
  // A 30 × 50 problem equals the 50 × 50 problem padded with zero rows: an
  // independent check of the rectangular path at a size brute force can't do.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(0.0, 3.0);
  const int64_t rows = 30, cols = 50;
  std::vector<double> c(static_cast<size_t>(rows * cols));
  for (auto& x : c) x = uni(rng);
  std::vector<double> padded(static_cast<size_t>(cols * cols), 0.0);
  std::copy(c.begin(), c.end(), padded.begin());
  const auto a = solve(c, rows, cols);
  expect_consistent(a, c, rows, cols);
  EXPECT_NEAR(a.total_cost, solve(padded, cols, cols).total_cost, 1e-9);
  // And the transposed problem has the same optimum.
  std::vector<double> t(c.size());
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t k = 0; k < cols; ++k)
      t[static_cast<size_t>(k * rows + r)] = c[static_cast<size_t>(r * cols + k)];
  EXPECT_NEAR(solve(t, cols, rows).total_cost, a.total_cost, 1e-9);
}

}  // namespace
}  // namespace dtcl::assignment
