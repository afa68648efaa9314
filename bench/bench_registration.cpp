// Registration benchmarks (issue 5): descriptor matching 1500 x 7500 (exact and approximate,
// recall of approximate vs exact as a counter), RANSAC + refinement for 1500 matches at 50%
// outliers, and one segment-based registration. Run on one core:
//   taskset -c 0 build/bin/bench_registration
#include <benchmark/benchmark.h>

#include "bench/tuned_main.h"
#include "registration/matching.h"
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

}  // namespace
}  // namespace jr

JR_BENCHMARK_MAIN()
