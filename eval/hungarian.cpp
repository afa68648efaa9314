#include "eval/hungarian.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace jr::eval {
namespace {

// Requires rows <= cols. Returns the column of each row.
std::vector<int> SolveWide(const std::vector<std::vector<double>>& a, size_t n, size_t m) {
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based arrays as in the classic formulation; column 0 is the virtual start.
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<size_t> p(m + 1, 0), way(m + 1, 0);
  for (size_t i = 1; i <= n; ++i) {
    p[0] = i;
    size_t j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {
      used[j0] = 1;
      const size_t i0 = p[j0];
      double delta = inf;
      size_t j1 = 0;
      for (size_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = a[i0 - 1][j - 1] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (size_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> row_to_col(n, -1);
  for (size_t j = 1; j <= m; ++j) {
    if (p[j] != 0) row_to_col[p[j] - 1] = static_cast<int>(j - 1);
  }
  return row_to_col;
}

}  // namespace

std::vector<int> SolveAssignmentMinCost(const std::vector<std::vector<double>>& cost) {
  const size_t rows = cost.size();
  if (rows == 0) return {};
  const size_t cols = cost[0].size();
  for (const auto& r : cost) {
    JR_CHECK(r.size() == cols, "SolveAssignment: ragged cost matrix");
    for (double c : r) JR_CHECK(std::isfinite(c), "SolveAssignment: non-finite cost");
  }
  if (cols == 0) return std::vector<int>(rows, -1);
  if (rows <= cols) return SolveWide(cost, rows, cols);
  std::vector<std::vector<double>> t(cols, std::vector<double>(rows));
  for (size_t r = 0; r < rows; ++r) {
    for (size_t c = 0; c < cols; ++c) t[c][r] = cost[r][c];
  }
  const std::vector<int> col_to_row = SolveWide(t, cols, rows);
  std::vector<int> out(rows, -1);
  for (size_t c = 0; c < cols; ++c) {
    if (col_to_row[c] >= 0) out[static_cast<size_t>(col_to_row[c])] = static_cast<int>(c);
  }
  return out;
}

std::vector<int> SolveAssignmentMaxScore(const std::vector<std::vector<double>>& score) {
  std::vector<std::vector<double>> cost = score;
  for (auto& r : cost) {
    for (double& c : r) c = -c;
  }
  return SolveAssignmentMinCost(cost);
}

}  // namespace jr::eval
