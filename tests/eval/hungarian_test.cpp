#include "eval/hungarian.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "core/error.h"
#include "core/rng.h"

namespace jr::eval {
namespace {

double Total(const std::vector<std::vector<double>>& c, const std::vector<int>& a) {
  double t = 0;
  for (size_t r = 0; r < a.size(); ++r) {
    if (a[r] >= 0) t += c[r][static_cast<size_t>(a[r])];
  }
  return t;
}

// Exhaustive minimum over injective row -> column maps (rows <= cols) or column -> row maps.
double BruteForceMin(const std::vector<std::vector<double>>& c) {
  const size_t rows = c.size(), cols = c[0].size();
  const size_t n = std::max(rows, cols);
  std::vector<size_t> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  double best = 1e300;
  do {
    double t = 0;
    for (size_t r = 0; r < rows; ++r) {
      if (perm[r] < cols) t += c[r][perm[r]];
    }
    best = std::min(best, t);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(Hungarian, ClassicThreeByThree) {
  const std::vector<std::vector<double>> c = {{4, 1, 3}, {2, 0, 5}, {3, 2, 2}};
  const auto a = SolveAssignmentMinCost(c);
  EXPECT_EQ(a, (std::vector<int>{1, 0, 2}));  // 1 + 2 + 2 = 5
  EXPECT_DOUBLE_EQ(Total(c, a), 5.0);
}

TEST(Hungarian, MaxScorePrefersTheLargestOverlapNotTheGreedyOne) {
  // Greedy takes (0,0)=10 then (1,1)=1: 11; optimal is (0,1)=9 + (1,0)=8 = 17.
  const std::vector<std::vector<double>> s = {{10, 9}, {8, 1}};
  EXPECT_EQ(SolveAssignmentMaxScore(s), (std::vector<int>{1, 0}));
}

TEST(Hungarian, RectangularLeavesExtraRowsUnassigned) {
  const std::vector<std::vector<double>> s = {{5, 0}, {6, 1}, {0, 7}};
  const auto a = SolveAssignmentMaxScore(s);
  EXPECT_EQ(a, (std::vector<int>{-1, 0, 1}));
  const auto wide = SolveAssignmentMaxScore({{1, 5, 2}});
  EXPECT_EQ(wide, (std::vector<int>{1}));
}

TEST(Hungarian, MatchesBruteForceOnRandomMatrices) {
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const size_t rows = 1 + rng.UniformInt(5), cols = 1 + rng.UniformInt(5);
    std::vector<std::vector<double>> c(rows, std::vector<double>(cols));
    for (auto& r : c) {
      for (double& v : r) v = std::floor(rng.Uniform(0, 20));
    }
    const auto a = SolveAssignmentMinCost(c);
    ASSERT_EQ(a.size(), rows);
    std::vector<int> used;
    for (int x : a) {
      if (x >= 0) used.push_back(x);
    }
    std::sort(used.begin(), used.end());
    EXPECT_EQ(std::adjacent_find(used.begin(), used.end()), used.end()) << "a column used twice";
    EXPECT_EQ(used.size(), std::min(rows, cols));
    EXPECT_DOUBLE_EQ(Total(c, a), BruteForceMin(c)) << "trial " << trial;
  }
}

TEST(Hungarian, EmptyAndBadInput) {
  EXPECT_TRUE(SolveAssignmentMinCost({}).empty());
  EXPECT_THROW(SolveAssignmentMinCost({{1, 2}, {3}}), Error);
  EXPECT_THROW(SolveAssignmentMinCost({{1, NAN}}), Error);
}

}  // namespace
}  // namespace jr::eval
