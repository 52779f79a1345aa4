// Exact rectangular linear assignment (minimum-cost bipartite matching).
//
// Given a rows × cols cost matrix, finds min(rows, cols) (row, col) pairs,
// each row and each column used at most once, whose summed cost is minimal —
// the problem scipy.optimize.linear_sum_assignment solves. The solver is a
// shortest-augmenting-path method with dual potentials (Jonker–Volgenant
// family, O(n² m) for n = min(rows, cols), m = max(rows, cols)); it is exact
// for any finite real costs. A cost of +infinity marks a forbidden pair.
//
// Plain C++ (no torch): the loss layer converts its tensors to a double
// buffer and calls this.
//
//   std::vector<double> c = {4, 1, 3,
//                            2, 0, 5};          // 2 rows × 3 cols
//   auto a = dtcl::assignment::solve(c.data(), 2, 3);
//   // a.row_to_col == {1, 0}, a.col_to_row == {1, 0, -1}, a.total_cost == 3
#pragma once

#include <cstdint>
#include <vector>

namespace dtcl::assignment {

/// The optimal assignment of a rows × cols problem.
struct Assignment {
  /// row_to_col[r]: the column assigned to row r, or -1 (only when rows > cols).
  std::vector<int64_t> row_to_col;
  /// col_to_row[c]: the row assigned to column c, or -1 (only when cols > rows).
  std::vector<int64_t> col_to_row;
  /// Sum of the chosen costs (0 for an empty problem).
  double total_cost = 0.0;
};

/// Solves the rectangular assignment problem.
///
/// Arguments:
///   cost — row-major rows × cols buffer (cost[r * cols + c]); finite values
///          or +infinity (forbidden pair). NaN and -infinity are rejected.
///   rows, cols — matrix size, either may be 0 (empty result).
/// Exactly min(rows, cols) pairs are assigned. Ties are broken
/// deterministically (the result depends only on the input).
/// Throws dtcl::Error(kRuntime, "linear_assignment") for NaN / -infinity
/// entries, negative sizes, or when no assignment of min(rows, cols) pairs
/// with finite total cost exists ("cost matrix is infeasible").
Assignment solve(const double* cost, int64_t rows, int64_t cols);

/// Convenience overload for a std::vector buffer of size rows * cols.
Assignment solve(const std::vector<double>& cost, int64_t rows, int64_t cols);

}  // namespace dtcl::assignment
