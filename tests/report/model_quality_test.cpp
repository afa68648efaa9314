// Known answers for the object model quality (eval/model_quality.h).
#include "eval/model_quality.h"

#include <gtest/gtest.h>

#include "core/rng.h"

namespace jr::eval {
namespace {

Mesh UnitSquareXY() {  // z = 0, [0,1]^2
  Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(MeshDistance, ExactAgainstAPlaneSquare) {
  const MeshDistance d(UnitSquareXY());
  EXPECT_NEAR(d.Distance({0.5f, 0.5f, 0.3f}), 0.3, 1e-6);
  EXPECT_NEAR(d.Distance({0.2f, 0.7f, -0.05f}), 0.05, 1e-6);
  EXPECT_NEAR(d.Distance({2.f, 0.5f, 0.f}), 1.0, 1e-6);  // beside an edge, outside the grid
  EXPECT_NEAR(d.Distance({2.f, 2.f, 1.f}), std::sqrt(3.0), 1e-5);  // nearest a corner
}

TEST(ModelQuality, OffsetModelGivesItsOffsetAndCompleteness) {
  ModelQualityOptions o;
  o.sample_spacing_m = 0.01;
  const Mesh sq = UnitSquareXY();
  const auto samples = SampleMeshSurface(sq, o);
  ASSERT_GT(samples.size(), 5000u);
  // Model: a 5 mm grid covering the left half of the square, lifted by 4 mm.
  std::vector<Eigen::Vector3f> pts;
  for (float x = 0; x <= 0.5f; x += 0.005f)
    for (float y = 0; y <= 1.0f; y += 0.005f) pts.emplace_back(x, y, 0.004f);
  const ModelQuality q = ScoreModel(pts, sq, samples, {}, o);
  ASSERT_TRUE(q.success) << q.reason;
  EXPECT_NEAR(q.accuracy_m, 0.004, 1e-5);
  // Samples within 1 cm: the left half plus a band of about 1 cm beyond x = 0.5.
  EXPECT_NEAR(q.completeness, 0.51, 0.02);
  // Only the right half counts as seen: almost none of it is covered.
  std::vector<bool> right(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) right[i] = samples[i].p_in_object.x() > 0.6f;
  const ModelQuality qr = ScoreModel(pts, sq, samples, right, o);
  EXPECT_NEAR(qr.completeness, 0.0, 1e-9);
  EXPECT_LT(qr.visible_samples, q.visible_samples);
}

TEST(ModelQuality, EmptyInputsAreNotScored) {
  ModelQualityOptions o;
  const Mesh sq = UnitSquareXY();
  const auto samples = SampleMeshSurface(sq, o);
  EXPECT_FALSE(ScoreModel({}, sq, samples, {}, o).success);
  EXPECT_FALSE(
      ScoreModel({{0, 0, 0}}, sq, samples, std::vector<bool>(samples.size(), false), o).success);
  o.radius_m = 0;
  EXPECT_THROW(o.Check(), Error);
}

TEST(ModelQuality, SamplingIsDeterministic) {
  ModelQualityOptions o;
  const auto a = SampleMeshSurface(UnitSquareXY(), o), b = SampleMeshSurface(UnitSquareXY(), o);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); i += 97) EXPECT_EQ(a[i].p_in_object, b[i].p_in_object);
}

}  // namespace
}  // namespace jr::eval
