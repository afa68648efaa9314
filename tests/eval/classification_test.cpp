#include "eval/classification.h"

#include <gtest/gtest.h>

#include <cmath>

namespace jr::eval {
namespace {

TEST(Classification, BinaryScoresMatchHandComputedNumbers) {
  ConfusionMatrix m({"static", "box"});
  m.Add(0, 0, 90);  // static kept static
  m.Add(0, 1, 10);  // static wrongly put in the box map
  m.Add(1, 1, 30);  // box points found
  m.Add(1, 0, 20);  // box points missed
  const ClassificationScores s = ScoreConfusion(m);
  EXPECT_EQ(s.n, 150);
  EXPECT_DOUBLE_EQ(s.accuracy, 120.0 / 150.0);
  EXPECT_DOUBLE_EQ(s.object_precision, 30.0 / 40.0);
  EXPECT_DOUBLE_EQ(s.object_recall, 30.0 / 50.0);
  EXPECT_DOUBLE_EQ(s.object_f1, 2 * 0.75 * 0.6 / (0.75 + 0.6));
  // Binary MCC = (TP TN - FP FN) / sqrt((TP+FP)(TP+FN)(TN+FP)(TN+FN)).
  const double mcc = (30.0 * 90 - 10.0 * 20) / std::sqrt(40.0 * 50 * 100 * 110);
  EXPECT_NEAR(s.mcc, mcc, 1e-12);
}

TEST(Classification, UnassignedAndUnmatchedColumns) {
  ConfusionMatrix m({"static", "box"});
  m.Add(0, m.UnassignedColumn(), 5);  // not assigned: neither right nor an object claim
  m.Add(1, m.UnmatchedColumn(), 5);   // put in a map that matches nothing: a wrong object claim
  m.Add(1, 1, 10);
  m.Add(0, 0, 10);
  const ClassificationScores s = ScoreConfusion(m);
  EXPECT_DOUBLE_EQ(s.accuracy, 20.0 / 30.0);
  EXPECT_DOUBLE_EQ(s.object_precision, 10.0 / 15.0);
  EXPECT_DOUBLE_EQ(s.object_recall, 10.0 / 15.0);
  const Json j = m.ToJson();
  EXPECT_EQ(j["columns"].size(), 4u);
  EXPECT_EQ(j["columns"][2], "unassigned");
  EXPECT_EQ(j["counts"][1][3], 5);
}

TEST(Classification, PerfectAndUndefinedScores) {
  ConfusionMatrix perfect({"static", "a", "b"});
  perfect.Add(0, 0, 7);
  perfect.Add(1, 1, 3);
  perfect.Add(2, 2, 4);
  const ClassificationScores s = ScoreConfusion(perfect);
  EXPECT_DOUBLE_EQ(s.accuracy, 1.0);
  EXPECT_DOUBLE_EQ(s.object_f1, 1.0);
  EXPECT_DOUBLE_EQ(s.mcc, 1.0);
  EXPECT_DOUBLE_EQ(s.class_f1[2], 1.0);
  ConfusionMatrix only_static({"static", "a"});
  only_static.Add(0, 0, 5);
  const ClassificationScores u = ScoreConfusion(only_static);
  EXPECT_TRUE(std::isnan(u.object_f1));
  EXPECT_TRUE(std::isnan(u.object_precision));
  EXPECT_TRUE(std::isnan(u.mcc));  // one class only: undefined, reported as null
}

}  // namespace
}  // namespace jr::eval
