#include "eval/stats.h"

#include <gtest/gtest.h>

#include <cmath>

namespace jr::eval {
namespace {

TEST(Stats, MedianOfEvenCountIsMeanOfTheTwoMiddleValues) {
  const ErrorStats s = ComputeStats({4.0, 1.0, 3.0, 2.0});
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_EQ(s.n, 4);
}

TEST(Stats, MedianOfOddCountIsTheMiddleValue) {
  EXPECT_DOUBLE_EQ(ComputeStats({5.0, 1.0, 2.0}).median, 2.0);
}

TEST(Stats, RmseIsThePopulationRootMeanSquare) {
  // sqrt((1 + 4 + 4 + 16) / 4) = sqrt(25 / 4) = 2.5 (population: divide by n, not n - 1).
  EXPECT_DOUBLE_EQ(ComputeStats({1.0, 2.0, 2.0, 4.0}).rmse, 2.5);
}

TEST(Stats, EmptyGivesZeroCount) {
  const ErrorStats s = ComputeStats({});
  EXPECT_EQ(s.n, 0);
  EXPECT_EQ(s.rmse, 0.0);
}

TEST(Stats, PercentileInterpolatesLinearlyBetweenRanks) {
  const std::vector<double> v = {10, 20, 30, 40, 50};
  EXPECT_DOUBLE_EQ(Percentile(v, 50), 30.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 95), 48.0);  // rank 3.8 -> 40 + 0.8 * 10
  EXPECT_DOUBLE_EQ(Percentile(v, 0), 10.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 100), 50.0);
  EXPECT_DOUBLE_EQ(Percentile({1, 2, 3, 4}, 50), 2.5);
}

TEST(Stats, NonFiniteBecomesNull) {
  EXPECT_TRUE(NumberOrNull(std::nan("")).is_null());
  EXPECT_TRUE(NumberOrNull(INFINITY).is_null());
  EXPECT_EQ(NumberOrNull(1.5).get<double>(), 1.5);
}

}  // namespace
}  // namespace jr::eval
