#include "registration/matching.h"

#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>

#include "core/error.h"
#include "registration/synthetic.h"

namespace jr {
namespace {

// Queries: noisy copies of the first `copies` train rows, then unrelated descriptors.
cv::Mat MakeQueries(Rng& rng, const cv::Mat& train, int copies, int unrelated) {
  cv::Mat q = test::PerturbDescriptors(rng, train.rowRange(0, copies), 6.0);
  if (unrelated > 0) cv::vconcat(q, test::RandomDescriptors(rng, unrelated), q);
  return q;
}

TEST(Matching, ExactEqualsOpenCvBruteForceWithRatio) {
  Rng rng(1);
  const cv::Mat train = test::RandomDescriptors(rng, 800);
  const cv::Mat query = MakeQueries(rng, train, 200, 100);
  MatcherOptions o;
  o.method = MatcherOptions::Method::kExact;
  const auto ours = MatchDescriptors(query, train, o);
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(query, train, knn, 2);
  std::vector<DescriptorMatch> ref;
  for (const auto& k : knn)
    if (k[0].distance < 0.8 * k[1].distance)
      ref.push_back({k[0].queryIdx, k[0].trainIdx, k[0].distance});
  ASSERT_GE(ref.size(), 190u);
  EXPECT_EQ(ours.size(), ref.size());
  EXPECT_DOUBLE_EQ(MatchRecall(ref, ours), 1.0);
  for (size_t i = 0; i < ours.size() && i < ref.size(); ++i)
    EXPECT_NEAR(ours[i].distance, ref[i].distance, 1e-2);
}

TEST(Matching, ApproximateRecallAgainstExact) {
  Rng rng(2);
  const cv::Mat train = test::RandomDescriptors(rng, 7500);
  const cv::Mat query = MakeQueries(rng, train, 750, 750);
  MatcherOptions exact;
  exact.method = MatcherOptions::Method::kExact;
  MatcherOptions approx;
  const auto e = MatchDescriptors(query, train, exact);
  const DescriptorIndex index(train, approx);
  EXPECT_TRUE(index.approximate());
  const auto a = index.Match(query);
  const double recall = MatchRecall(e, a);
  EXPECT_GE(recall, 0.95);
  RecordProperty("recall", std::to_string(recall));
  // Deterministic: a second index with the same seed gives the same matches.
  const auto a2 = DescriptorIndex(train, approx).Match(query);
  ASSERT_EQ(a.size(), a2.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].train, a2[i].train);
}

bool SameMatches(const std::vector<DescriptorMatch>& a, const std::vector<DescriptorMatch>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].query != b[i].query || a[i].train != b[i].train || a[i].distance != b[i].distance)
      return false;
  }
  return true;
}

TEST(Matching, IndexCacheReusesOnlyIdenticalRowsAndOptionsAndMatchesAFreshIndex) {
  Rng rng(5);
  const cv::Mat train = test::RandomDescriptors(rng, 3000);
  const cv::Mat query = MakeQueries(rng, train, 300, 300);
  const MatcherOptions approx;
  const auto fresh = MatchDescriptors(query, train, approx);
  DescriptorIndexCache cache(2);
  EXPECT_TRUE(SameMatches(cache.Get(train, approx).Match(query), fresh));
  EXPECT_TRUE(SameMatches(cache.Get(train.clone(), approx).Match(query), fresh));
  EXPECT_EQ(cache.misses(), 1);
  EXPECT_EQ(cache.hits(), 1) << "byte-identical rows (another buffer) reuse the index";
  // One changed value is another set: a new index, whose matches are those of a fresh one.
  cv::Mat changed = train.clone();
  changed.at<float>(17, 3) += 1.f;
  EXPECT_TRUE(SameMatches(cache.Get(changed, approx).Match(query),
                          MatchDescriptors(query, changed, approx)));
  EXPECT_EQ(cache.misses(), 2);
  // Other options are another index too.
  MatcherOptions more_probes = approx;
  more_probes.ivf_probes = 8;
  EXPECT_TRUE(SameMatches(cache.Get(train, more_probes).Match(query),
                          MatchDescriptors(query, train, more_probes)));
  EXPECT_EQ(cache.misses(), 3);
  // Capacity 2: the third index replaced the least recently used one, train with approx; so
  // more_probes is a hit and approx again a miss.
  cache.Get(train, more_probes);
  EXPECT_EQ(cache.hits(), 2);
  cache.Get(train, approx);
  EXPECT_EQ(cache.misses(), 4);
  // Rows of the wrong type are refused as by DescriptorIndex itself.
  cv::Mat ints(10, 128, CV_8U, cv::Scalar(0));
  EXPECT_THROW(cache.Get(ints, approx), Error);
}

TEST(Matching, MutualCheckKeepsTheCloserQuery) {
  Rng rng(3);
  const cv::Mat train = test::RandomDescriptors(rng, 50);
  cv::Mat query;
  cv::vconcat(test::PerturbDescriptors(rng, train.row(0), 2.0),
              test::PerturbDescriptors(rng, train.row(0), 8.0), query);
  MatcherOptions o;
  o.method = MatcherOptions::Method::kExact;
  EXPECT_EQ(MatchDescriptors(query, train, o).size(), 2u);
  o.mutual = true;
  const auto m = MatchDescriptors(query, train, o);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].query, 0);
  EXPECT_EQ(m[0].train, 0);
}

TEST(Matching, BadInputsThrow) {
  cv::Mat u8(10, 128, CV_8U, cv::Scalar(1));
  EXPECT_THROW(DescriptorIndex(u8, {}), Error);
  Rng rng(4);
  const cv::Mat train = test::RandomDescriptors(rng, 10);
  const cv::Mat query = test::RandomDescriptors(rng, 3, 4, 64);
  EXPECT_THROW(DescriptorIndex(train, {}).Match(query), Error);
  MatcherOptions o;
  o.ratio = 0;
  EXPECT_THROW(o.Check(), Error);
}

TEST(Matching, PlanesUnderPoseHypothesis) {
  Rng rng(5);
  const Rigid3 T = test::RandomPose(rng);
  std::vector<PlaneMeasurement> meas;
  std::vector<PlaneLandmark> lms;
  const Eigen::Vector3d normals[3] = {{0, -1, -0.2}, {1, 0, -0.5}, {-0.4, 0.3, -1}};
  for (int i = 0; i < 3; ++i) {
    PlaneMeasurement p;
    p.normal = normals[i].normalized();
    p.d = 1.0 + i;
    meas.push_back(p);
    lms.push_back(test::PlaneToMap(p, T));
  }
  std::reverse(lms.begin(), lms.end());
  const auto pairs = MatchPlanes(meas, lms, T, {});
  ASSERT_EQ(pairs.size(), 3u);
  for (const auto& p : pairs) EXPECT_EQ(p.landmark, 2 - p.measurement);
  const Rigid3 wrong =
      T * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
                 Eigen::Vector3d::Zero());
  EXPECT_TRUE(MatchPlanes(meas, lms, wrong, {}).empty());
}

// `n` random points visible from map_from_camera T: landmarks (ids from first_id) and their
// 3D measurements at the same pixels, in the same order.
void AddVisiblePoints(Rng& rng, const Intrinsics& K, const Rigid3& T, int n, int first_id,
                      LandmarkSet* map, FrameFeatures* frame) {
  for (int i = 0; i < n; ++i) {
    Eigen::Vector2d uv;
    double z;
    PointLandmark l;
    test::RandomVisiblePoint(rng, K, T, &uv, &z, &l.p_in_map);
    l.id = first_id + i;
    map->points.push_back(l);
    PointMeasurement m;
    m.uv = uv;
    m.has_depth = true;
    m.p_in_camera = K.Backproject(uv.x(), uv.y(), z);
    frame->points.push_back(m);
  }
}

TEST(Matching, ByProjectionWithPredictedPose) {
  Rng rng(6);
  const Intrinsics K;
  const Rigid3 T = test::RandomPose(rng);
  LandmarkSet map;
  FrameFeatures frame;
  map.descriptors = test::RandomDescriptors(rng, 300);
  AddVisiblePoints(rng, K, T, 300, 1000, &map, &frame);
  frame.descriptors = test::PerturbDescriptors(rng, map.descriptors, 4.0);
  const Rigid3 predicted = T * test::RandomPose(rng, 0.5, 0.01);
  const auto matches = MatchByProjection(frame, map, predicted, K, {});
  int correct = 0;
  for (const auto& m : matches) correct += m.query == m.train;
  EXPECT_GE(correct, 285);
  EXPECT_EQ(correct, static_cast<int>(matches.size()));
}

// A landmark's other views (ViewDescriptors): the frame shows each landmark as one of its views
// saw it, not as its creating descriptor; with the views every landmark matches, without them
// none does. The ratio test is between landmarks: two views of one landmark near the query do
// not make it ambiguous.
TEST(Matching, ByProjectionComparesEveryViewOfALandmark) {
  Rng rng(8);
  const Intrinsics K;
  const Rigid3 T = test::RandomPose(rng);
  LandmarkSet map;
  FrameFeatures frame;
  const int n = 100;
  map.descriptors = test::RandomDescriptors(rng, n);
  const cv::Mat seen = test::RandomDescriptors(rng, n);  // how a later keyframe saw them
  AddVisiblePoints(rng, K, T, n, 0, &map, &frame);
  frame.descriptors = test::PerturbDescriptors(rng, seen, 4.0);
  ProjectionMatchOptions o;
  o.radius_px = 400.0;  // most landmarks are candidates of every point: the ratio test decides
  o.ratio = 0.8;
  ViewDescriptors views;
  cv::vconcat(seen, test::PerturbDescriptors(rng, seen, 2.0), views.descriptors);
  for (int copy = 0; copy < 2; ++copy)
    for (int i = 0; i < n; ++i) views.owner.push_back(i);
  const auto with = MatchByProjection(frame, map, T, K, o, &views);
  int correct = 0;
  for (const auto& m : with) correct += m.query == m.train;
  EXPECT_GE(correct, 95);
  EXPECT_EQ(correct, static_cast<int>(with.size()));
  int chance = 0;
  for (const auto& m : MatchByProjection(frame, map, T, K, o)) chance += m.query == m.train;
  EXPECT_LE(chance, 5);
  // The same matches against descriptors prepared once (as the relocalisation does for its many
  // pose hypotheses).
  const LandmarkDescriptors prepared(map, &views);
  const auto again = MatchByProjection(frame, prepared, T, K, o);
  ASSERT_EQ(again.size(), with.size());
  for (size_t i = 0; i < with.size(); ++i) {
    EXPECT_EQ(again[i].query, with[i].query);
    EXPECT_EQ(again[i].train, with[i].train);
    EXPECT_EQ(again[i].distance, with[i].distance);
  }
  views.owner.pop_back();
  EXPECT_THROW(MatchByProjection(frame, map, T, K, o, &views), Error);
  views.owner.push_back(n);  // no such landmark
  EXPECT_THROW(LandmarkDescriptors(map, &views), Error);
}

// A landmark's distance is that of the nearest of its descriptors: its own row or any view row it
// owns, whatever the order of the views.
TEST(Matching, LandmarkDescriptorsTakeTheNearestOfEveryView) {
  Rng rng(9);
  LandmarkSet map;
  map.points.resize(3);
  map.descriptors = test::RandomDescriptors(rng, 3);
  const cv::Mat query = test::RandomDescriptors(rng, 1);
  ViewDescriptors views;
  // Landmark 1: a far view, then the query itself; landmark 2: one far view.
  cv::vconcat(std::vector<cv::Mat>{test::RandomDescriptors(rng, 1), query.clone(),
                                   test::RandomDescriptors(rng, 1)},
              views.descriptors);
  views.owner = {1, 1, 2};
  const float* q = query.ptr<float>(0);
  const int dim = map.descriptors.cols;
  const LandmarkDescriptors with(map, &views), without(map);
  for (int l = 0; l < 3; ++l) {
    EXPECT_EQ(without.SquaredDistance(q, l), SquaredL2(q, map.descriptors.ptr<float>(l), dim));
  }
  EXPECT_EQ(with.SquaredDistance(q, 0), without.SquaredDistance(q, 0));  // no views
  EXPECT_EQ(with.SquaredDistance(q, 1), 0.f);
  EXPECT_EQ(
      with.SquaredDistance(q, 2),
      std::min(without.SquaredDistance(q, 2), SquaredL2(q, views.descriptors.ptr<float>(2), dim)));
  EXPECT_GT(without.SquaredDistance(q, 1), 0.f);
}

}  // namespace
}  // namespace jr
