// Registration benchmarks (issue 5): descriptor matching 1500 x 7500 (exact and approximate,
// recall of approximate vs exact as a counter), RANSAC + refinement for 1500 matches at 50%
// outliers, one segment-based registration, and the plane-triplet hypotheses of an object map's
// relocalisation. Run on one core:
//   taskset -c 0 build/bin/bench_registration
#include <benchmark/benchmark.h>

#include "bench/tuned_main.h"
#include "registration/matching.h"
#include "registration/plane_hypotheses.h"
#include "registration/ransac.h"
#include "registration/registration.h"
#include "registration/synthetic.h"

namespace jr {
namespace {

struct MatchData {
  cv::Mat train, query;
  MatchData() {
    Rng rng(1);
    train = test::RandomDescriptors(rng, 7500);
    // Half the frame descriptors re-observe landmarks, half are new.
    cv::vconcat(test::PerturbDescriptors(rng, train.rowRange(0, 750), 12.0),
                test::RandomDescriptors(rng, 750), query);
  }
};
const MatchData& Data() {
  static const MatchData d;
  return d;
}

void BM_MatchExact(benchmark::State& state) {
  MatcherOptions o;
  o.method = MatcherOptions::Method::kExact;
  const DescriptorIndex index(Data().train, o);
  size_t n = 0;
  for (auto _ : state) {
    auto m = index.Match(Data().query);
    n = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["matches"] = static_cast<double>(n);
}
BENCHMARK(BM_MatchExact)->Unit(benchmark::kMillisecond);

void BM_MatchApproximate(benchmark::State& state) {
  MatcherOptions exact;
  exact.method = MatcherOptions::Method::kExact;
  const auto reference = MatchDescriptors(Data().query, Data().train, exact);
  MatcherOptions o;
  o.ivf_probes = static_cast<int>(state.range(0));
  const DescriptorIndex index(Data().train, o);
  std::vector<DescriptorMatch> m;
  for (auto _ : state) {
    m = index.Match(Data().query);
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["recall"] = MatchRecall(reference, m);
  state.counters["matches"] = static_cast<double>(m.size());
}
BENCHMARK(BM_MatchApproximate)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

void BM_BuildApproximateIndex(benchmark::State& state) {
  for (auto _ : state) {
    DescriptorIndex index(Data().train, MatcherOptions{});
    benchmark::DoNotOptimize(&index);
  }
}
BENCHMARK(BM_BuildApproximateIndex)->Unit(benchmark::kMillisecond);

void BM_RansacRefine1500At50PercentOutliers(benchmark::State& state) {
  Rng rng(2);
  const Intrinsics K;
  const Rigid3 T = test::RandomPose(rng);
  Correspondences c;
  c.camera = K;
  test::NoiseModel noise;
  noise.kinect_depth = true;
  noise.pixel_sigma = 0.5;
  test::AddPoints(rng, K, T, 750, 750, 0.2, noise, &c);
  uint64_t seed = 0;
  int iterations = 0;
  double err = 0;
  for (auto _ : state) {
    const RansacResult r = EstimatePoseRansac(c, {}, ++seed);
    iterations = r.iterations;
    err = test::TranslationError(r.map_from_camera, T);
    benchmark::DoNotOptimize(r.num_inliers);
  }
  state.counters["iterations"] = iterations;
  state.counters["translation_error_mm"] = err * 1000;
}
BENCHMARK(BM_RansacRefine1500At50PercentOutliers)->Unit(benchmark::kMillisecond);

// The small-object scene of the registration test, scaled up: 1500 frame points, 7 segments.
void BM_SegmentRegistration(benchmark::State& state) {
  Rng rng(3);
  const Intrinsics K;
  const Rigid3 object_from_camera = test::RandomPose(rng, 60.0, 0.3);
  LandmarkSet map;
  map.descriptors = test::RandomDescriptors(rng, 600);
  FrameFeatures frame;
  std::vector<cv::Mat> rows;
  MapSegment ms;
  ms.id = 1;
  ms.vlad.assign(64, 0.f);
  ms.vlad[0] = 1.f;
  Segment fs;
  fs.vlad = ms.vlad;
  for (int i = 0; i < 600; ++i) {
    Eigen::Vector2d uv;
    double z;
    PointLandmark l;
    test::RandomVisiblePoint(rng, K, object_from_camera, &uv, &z, &l.p_in_map);
    l.id = i;
    map.points.push_back(l);
    if (i < 150) {
      ms.point_ids.push_back(i);
      PointMeasurement m;
      m.uv = uv;
      m.has_depth = true;
      m.p_in_camera = K.Backproject(uv.x(), uv.y(), z + rng.Normal(0, DepthSigma(z)));
      fs.points.push_back(static_cast<int>(frame.points.size()));
      frame.points.push_back(m);
      rows.push_back(test::PerturbDescriptors(rng, map.descriptors.row(i), 4.0));
    }
  }
  map.segments.push_back(ms);
  frame.segments.push_back(fs);
  for (int s = 0; s < 6; ++s) {
    Segment seg;
    seg.vlad.assign(64, 0.f);
    seg.vlad[s + 1] = 1.f;
    for (int i = 0; i < 225; ++i) {
      Eigen::Vector2d uv;
      double z;
      Eigen::Vector3d p;
      test::RandomVisiblePoint(rng, K, Rigid3(), &uv, &z, &p);
      PointMeasurement m;
      m.uv = uv;
      m.has_depth = true;
      m.p_in_camera = p;
      seg.points.push_back(static_cast<int>(frame.points.size()));
      frame.points.push_back(m);
      rows.push_back(test::RandomDescriptors(rng, 1));
    }
    frame.segments.push_back(seg);
  }
  cv::vconcat(rows, frame.descriptors);
  bool ok = false;
  for (auto _ : state) {
    const SegmentRegistrationResult r = RegisterSegments(frame, K, map, {}, 1);
    ok = r.registration.success;
    benchmark::DoNotOptimize(r.registration.num_inliers);
  }
  state.counters["success"] = ok;
  state.counters["frame_points"] = static_cast<double>(frame.points.size());
}
BENCHMARK(BM_SegmentRegistration)->Unit(benchmark::kMillisecond);

// PlaneTripletHypotheses with 12 frame planes (a box's three faces among 9 other planes at
// random orientations within 2 m) against an object map of L plane landmarks (the box's four
// faces and L - 4 random planes; the shipped scenes' object maps hold 3-13). Arg: L.
void BM_PlaneTripletHypotheses(benchmark::State& state) {
  const int L = static_cast<int>(state.range(0));
  Rng rng(7);
  auto random_unit = [&] {
    return Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)).normalized();
  };
  const Rigid3 map_from_camera = LookAt({0.8, 0.6, 0.7}, {0, 0, 0}, {0, 0, 1});
  const Rigid3 camera_from_map = map_from_camera.Inverse();
  std::vector<PlaneLandmark> landmarks;
  const Eigen::Vector3d face_n[4] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  const double face_h[4] = {0.05, 0.10, 0.075, 0.10};
  for (int i = 0; i < L; ++i) {
    PlaneLandmark l;
    l.id = i;
    l.normal = i < 4 ? face_n[i] : random_unit();
    l.d = i < 4 ? -face_h[i] : rng.Uniform(-0.2, 0.2);
    landmarks.push_back(l);
  }
  std::vector<PlaneMeasurement> planes;
  auto observe = [&](const Eigen::Vector3d& n, double d, const Eigen::Vector3d& point) {
    PlaneMeasurement m;
    m.normal = map_from_camera.R().transpose() * n;
    m.d = d + n.dot(map_from_camera.translation);
    if (m.d < 0) m.normal = -m.normal, m.d = -m.d;
    m.centroid = camera_from_map * point;
    m.pixel_count = 1000 + static_cast<int>(planes.size());
    planes.push_back(m);
  };
  for (int i = 0; i < 3; ++i) observe(face_n[i], -face_h[i], face_n[i] * face_h[i]);
  for (int i = 0; i < 9; ++i) {
    const Eigen::Vector3d n = random_unit();
    const Eigen::Vector3d p(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    observe(n, -n.dot(p), p);
  }
  std::vector<int> all(planes.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  size_t n = 0;
  for (auto _ : state) {
    const auto h = PlaneTripletHypotheses(planes, all, landmarks, Eigen::Vector3d::Zero(), {});
    n = h.size();
    benchmark::DoNotOptimize(h.data());
  }
  state.counters["hypotheses"] = static_cast<double>(n);
}
BENCHMARK(BM_PlaneTripletHypotheses)->Arg(4)->Arg(13)->Arg(24)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace jr

JR_BENCHMARK_MAIN()
