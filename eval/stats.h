#pragma once
// Summary statistics of error samples, defined once so every metric reports the same way:
// RMSE is the population root mean square sqrt(sum e^2 / n); the median of an even count is the
// mean of the two middle values; percentiles interpolate linearly between closest ranks (numpy's
// default), so Percentile(x, 50) == median.
#include <vector>

#include "io/json.h"

namespace jr::eval {

struct ErrorStats {
  int n = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double max = 0.0;
  double min = 0.0;
};

// Statistics of the samples (any order); n = 0 gives all zeros.
ErrorStats ComputeStats(std::vector<double> samples);

// p in [0, 100]; samples need not be sorted; empty gives 0.
double Percentile(std::vector<double> samples, double p);

// A number, or null for NaN / infinity (a metric that could not be computed).
Json NumberOrNull(double v);

}  // namespace jr::eval
