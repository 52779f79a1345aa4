#include "core/assignment/linear_assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace dtcl::assignment {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr const char* kWhere = "linear_assignment";

// Shortest augmenting paths with potentials on an n × m matrix, n <= m.
// `at(i, j)` reads cost of row i, column j (0-based). Rows are added one at
// a time; for each, a Dijkstra search over columns on the reduced costs
// c(i, j) - u[i] - v[j] (kept >= 0 by the potentials) finds the cheapest
// augmenting path to a free column, then the matching is flipped along it.
// Index 0 of `col_row` / `way` is a virtual column that holds the row being
// inserted, which keeps the path bookkeeping branch-free.
template <class At>
std::vector<int64_t> augment_all(int64_t n, int64_t m, const At& at) {
  std::vector<double> u(static_cast<size_t>(n + 1), 0.0);
  std::vector<double> v(static_cast<size_t>(m + 1), 0.0);
  std::vector<int64_t> col_row(static_cast<size_t>(m + 1), 0);  // 1-based rows
  std::vector<int64_t> way(static_cast<size_t>(m + 1), 0);
  std::vector<double> min_reduced(static_cast<size_t>(m + 1));
  std::vector<char> used(static_cast<size_t>(m + 1));

  for (int64_t i = 1; i <= n; ++i) {
    col_row[0] = i;
    int64_t j0 = 0;
    std::fill(min_reduced.begin(), min_reduced.end(), kInf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[static_cast<size_t>(j0)] = 1;
      const int64_t i0 = col_row[static_cast<size_t>(j0)];
      double delta = kInf;
      int64_t j1 = -1;
      for (int64_t j = 1; j <= m; ++j) {
        if (used[static_cast<size_t>(j)]) continue;
        const double c = at(i0 - 1, j - 1);
        // NOTE: a forbidden (+inf) pair stays +inf; potentials stay finite
        // because delta below is finite whenever we continue.
        const double reduced = c - u[static_cast<size_t>(i0)] - v[static_cast<size_t>(j)];
        if (reduced < min_reduced[static_cast<size_t>(j)]) {
          min_reduced[static_cast<size_t>(j)] = reduced;
          way[static_cast<size_t>(j)] = j0;
        }
        if (min_reduced[static_cast<size_t>(j)] < delta) {
          delta = min_reduced[static_cast<size_t>(j)];
          j1 = j;
        }
      }
      if (j1 < 0 || !std::isfinite(delta)) {
        DTCL_FAIL(ErrorKind::kRuntime, kWhere, "cost matrix is infeasible");
      }
      for (int64_t j = 0; j <= m; ++j) {
        if (used[static_cast<size_t>(j)]) {
          u[static_cast<size_t>(col_row[static_cast<size_t>(j)])] += delta;
          v[static_cast<size_t>(j)] -= delta;
        } else {
          min_reduced[static_cast<size_t>(j)] -= delta;
        }
      }
      j0 = j1;
    } while (col_row[static_cast<size_t>(j0)] != 0);
    // Flip the matching along the path back to the virtual column.
    do {
      const int64_t j1 = way[static_cast<size_t>(j0)];
      col_row[static_cast<size_t>(j0)] = col_row[static_cast<size_t>(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  // Row (0-based) of every column, -1 for free columns.
  std::vector<int64_t> out(static_cast<size_t>(m), -1);
  for (int64_t j = 1; j <= m; ++j)
    out[static_cast<size_t>(j - 1)] = col_row[static_cast<size_t>(j)] - 1;
  return out;
}

}  // namespace

Assignment solve(const double* cost, int64_t rows, int64_t cols) {
  DTCL_CHECK(rows >= 0 && cols >= 0, ErrorKind::kRuntime, kWhere,
             "expected non-negative sizes, got ", rows, " x ", cols);
  Assignment a;
  a.row_to_col.assign(static_cast<size_t>(rows), -1);
  a.col_to_row.assign(static_cast<size_t>(cols), -1);
  if (rows == 0 || cols == 0) return a;
  for (int64_t k = 0; k < rows * cols; ++k) {
    const double c = cost[k];
    DTCL_CHECK(!std::isnan(c) && c != -kInf, ErrorKind::kRuntime, kWhere,
               "expected finite or +inf costs, got ", c, " at (", k / cols, ", ", k % cols, ")");
  }
  if (rows <= cols) {
    const auto col_row =
        augment_all(rows, cols, [&](int64_t i, int64_t j) { return cost[i * cols + j]; });
    for (int64_t j = 0; j < cols; ++j) {
      const int64_t r = col_row[static_cast<size_t>(j)];
      if (r < 0) continue;
      a.col_to_row[static_cast<size_t>(j)] = r;
      a.row_to_col[static_cast<size_t>(r)] = j;
    }
  } else {
    // More rows than columns: solve the transpose so the inner loop runs
    // over the longer side.
    const auto row_col =
        augment_all(cols, rows, [&](int64_t i, int64_t j) { return cost[j * cols + i]; });
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t c = row_col[static_cast<size_t>(r)];
      if (c < 0) continue;
      a.row_to_col[static_cast<size_t>(r)] = c;
      a.col_to_row[static_cast<size_t>(c)] = r;
    }
  }
  for (int64_t r = 0; r < rows; ++r) {
    const int64_t c = a.row_to_col[static_cast<size_t>(r)];
    if (c >= 0) a.total_cost += cost[r * cols + c];
  }
  return a;
}

Assignment solve(const std::vector<double>& cost, int64_t rows, int64_t cols) {
  DTCL_CHECK(static_cast<int64_t>(cost.size()) == rows * cols, ErrorKind::kRuntime, kWhere,
             "expected ", rows * cols, " costs, got ", cost.size());
  return solve(cost.data(), rows, cols);
}

}  // namespace dtcl::assignment
