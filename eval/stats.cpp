#include "eval/stats.h"

#include <algorithm>
#include <cmath>

namespace jr::eval {

ErrorStats ComputeStats(std::vector<double> samples) {
  ErrorStats s;
  s.n = static_cast<int>(samples.size());
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  double sum = 0.0, sum_sq = 0.0;
  for (double v : samples) {
    sum += v;
    sum_sq += v * v;
  }
  const size_t n = samples.size();
  s.mean = sum / static_cast<double>(n);
  s.rmse = std::sqrt(sum_sq / static_cast<double>(n));
  s.median = n % 2 == 1 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
  s.min = samples.front();
  s.max = samples.back();
  return s;
}

double Percentile(std::vector<double> samples, double p) {
  if (samples.empty()) return 0.0;
  std::sort(samples.begin(), samples.end());
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(samples.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(rank));
  const size_t hi = std::min(lo + 1, samples.size() - 1);
  const double w = rank - static_cast<double>(lo);
  return (1.0 - w) * samples[lo] + w * samples[hi];
}

Json NumberOrNull(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

}  // namespace jr::eval
