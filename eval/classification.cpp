#include "eval/classification.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace jr::eval {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
double Ratio(double a, double b) { return b > 0 ? a / b : kNaN; }
}  // namespace

ConfusionMatrix::ConfusionMatrix(std::vector<std::string> class_names)
    : classes(std::move(class_names)) {
  JR_CHECK(!classes.empty(), "ConfusionMatrix: needs at least the static class");
  counts.assign(classes.size(), std::vector<long long>(classes.size() + 2, 0));
}

void ConfusionMatrix::Add(int gt_class, int predicted_column, long long n) {
  JR_CHECK(gt_class >= 0 && gt_class < NumClasses() && predicted_column >= 0 &&
               predicted_column < NumClasses() + 2,
           "ConfusionMatrix::Add: cell (", gt_class, ", ", predicted_column, ") out of range");
  counts[static_cast<size_t>(gt_class)][static_cast<size_t>(predicted_column)] += n;
}

void ConfusionMatrix::Add(const ConfusionMatrix& o) {
  JR_CHECK(o.classes == classes, "ConfusionMatrix::Add: different classes");
  for (size_t r = 0; r < counts.size(); ++r) {
    for (size_t c = 0; c < counts[r].size(); ++c) counts[r][c] += o.counts[r][c];
  }
}

long long ConfusionMatrix::Total() const {
  long long t = 0;
  for (const auto& r : counts) {
    for (long long c : r) t += c;
  }
  return t;
}

Json ConfusionMatrix::ToJson() const {
  Json cols = classes;
  cols.push_back("unassigned");
  cols.push_back("unmatched");
  return {{"rows", classes}, {"columns", cols}, {"counts", counts}};
}

ClassificationScores ScoreConfusion(const ConfusionMatrix& m) {
  ClassificationScores s;
  const size_t k = m.classes.size(), cols = k + 2;
  std::vector<double> t(cols, 0.0), p(cols, 0.0);  // true and predicted count per column class
  double trace = 0.0, n = 0.0;
  for (size_t r = 0; r < k; ++r) {
    for (size_t c = 0; c < cols; ++c) {
      const double v = static_cast<double>(m.counts[r][c]);
      t[r] += v;
      p[c] += v;
      n += v;
      if (r == c) trace += v;
    }
  }
  s.n = static_cast<long long>(n);
  s.accuracy = Ratio(trace, n);
  double tp = 0.0, actual = 0.0, predicted = 0.0;
  for (size_t c = 1; c < k; ++c) {
    tp += static_cast<double>(m.counts[c][c]);
    actual += t[c];
    predicted += p[c];
  }
  predicted += p[k + 1];  // an unmatched map claims its points move
  s.object_precision = Ratio(tp, predicted);
  s.object_recall = Ratio(tp, actual);
  s.object_f1 = Ratio(2.0 * tp, predicted + actual);
  for (size_t c = 0; c < k; ++c) {
    const double d = static_cast<double>(m.counts[c][c]);
    s.class_precision.push_back(Ratio(d, p[c]));
    s.class_recall.push_back(Ratio(d, t[c]));
    s.class_f1.push_back(Ratio(2.0 * d, p[c] + t[c]));
  }
  double sum_pt = 0.0, sum_pp = 0.0, sum_tt = 0.0;
  for (size_t c = 0; c < cols; ++c) {
    sum_pt += p[c] * t[c];
    sum_pp += p[c] * p[c];
    sum_tt += t[c] * t[c];
  }
  const double den = std::sqrt((n * n - sum_pp) * (n * n - sum_tt));
  s.mcc = den > 0 ? (trace * n - sum_pt) / den : kNaN;
  return s;
}

}  // namespace jr::eval
