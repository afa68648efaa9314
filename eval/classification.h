#pragma once
// Scores of the static/object classification of point measurements (docs/run-folder.md,
// "Classification"). Rows are ground-truth classes {static, model 1..K-1}; columns are the same
// classes followed by "unassigned" (map -1) and "unmatched" (a map assigned to no ground truth).
#include <string>
#include <vector>

#include "io/json.h"

namespace jr::eval {

struct ConfusionMatrix {
  std::vector<std::string> classes;            // ground-truth classes; [0] is the static scene
  std::vector<std::vector<long long>> counts;  // [gt class][predicted column], K x (K + 2)

  explicit ConfusionMatrix(std::vector<std::string> class_names = {"static"});
  int NumClasses() const { return static_cast<int>(classes.size()); }
  int UnassignedColumn() const { return NumClasses(); }
  int UnmatchedColumn() const { return NumClasses() + 1; }
  void Add(int gt_class, int predicted_column, long long n = 1);
  void Add(const ConfusionMatrix& other);
  long long Total() const;
  Json ToJson() const;  // {"rows": [...], "columns": [...], "counts": [[...]]}
};

struct ClassificationScores {
  long long n = 0;
  double accuracy = 0.0;  // trace / n
  // Object = any class but static. A prediction is object-positive when its column is an
  // object class or an unmatched map; true positive when it is the right object class.
  double object_precision = 0.0;  // NaN when nothing was predicted object
  double object_recall = 0.0;     // NaN when no ground-truth object point
  double object_f1 = 0.0;         // 2 TP / (predicted + actual); NaN when both are 0
  double mcc = 0.0;               // multi-class MCC (Gorodkin 2004); NaN when undefined
  std::vector<double> class_precision, class_recall, class_f1;  // per ground-truth class
};

ClassificationScores ScoreConfusion(const ConfusionMatrix& m);

}  // namespace jr::eval
