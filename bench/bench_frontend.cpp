// Front-end benchmarks on a 640x480 synthetic room (floor, wall, box, sphere) with procedural
// textures and Kinect depth noise, generated here with a fixed seed (tests/frontend/
// synthetic_scene.h): points (SIFT, both presets), planes (the three AHC phases as counters; with
// the colour image, as the front end calls it),
// depth segments, segment grouping, VLAD, and the whole front end with 1 and 2 threads; and plane
// extraction on the shipped scenes' rendered frames (BM_PlanesScenes).
// OpenCV's own thread pool is set to 1 thread so that "threads" means the front end's threads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <opencv2/core/utility.hpp>

#include "bench/scene_frames.h"
#include "bench/tuned_main.h"
#include "core/host_probe.h"
#include "core/timer.h"
#include "eval/stats.h"
#include "frontend/depth_util.h"
#include "frontend/frontend.h"
#include "frontend/procedural.h"
#include "tests/frontend/synthetic_scene.h"

namespace jr {
namespace {

const test::SynthFrame& Frame() {
  static const test::SynthFrame frame = test::RenderSynth(test::RoomScene(true), true, 42);
  return frame;
}
const Intrinsics& Intr() {
  static const Intrinsics k;
  return k;
}
const cv::Mat& Depth() {
  static const cv::Mat d = SanitizeDepth(Frame().depth, 0.3, 6.0);
  return d;
}
const Vocabulary& Vocab() {
  static const Vocabulary v = [] {
    PointOptions po;
    cv::Mat all;
    for (uint64_t s = 0; s < 6; ++s) {
      const PointResult p =
          ExtractPoints(MakeProceduralImage(640, 480, 500 + s), cv::Mat(), Intrinsics(), po);
      all.push_back(p.descriptors);
    }
    KMeansOptions ko;
    ko.max_iterations = 20;
    return TrainVocabulary(all, ko, "sift", "bench");
  }();
  return v;
}

void BM_Points(benchmark::State& state) {
  cv::setNumThreads(1);
  PointOptions o;
  o.upsample = state.range(0) != 0;
  o.max_features = static_cast<int>(state.range(1));
  size_t n = 0, n3 = 0;
  for (auto _ : state) {
    const PointResult r = ExtractPoints(Frame().bgr, Depth(), Intr(), o);
    n = r.points.size();
    n3 = 0;
    for (const auto& p : r.points) n3 += p.has_depth;
  }
  state.counters["keypoints"] = static_cast<double>(n);
  state.counters["points_3d"] = static_cast<double>(n3);
}
// max_features 100000 = uncapped: how many keypoints each preset finds.
BENCHMARK(BM_Points)
    ->ArgNames({"upsample", "max_features"})
    ->Args({1, 1000})
    ->Args({0, 1000})
    ->Args({1, 100000})
    ->Args({0, 100000})
    ->Unit(benchmark::kMillisecond);

void BM_Planes(benchmark::State& state) {
  double init = 0, merge = 0, refine = 0;
  size_t planes = 0;
  PlaneWorkspace ws;
  const double probe_before_ms = HostProbeDefaultMs();
  for (auto _ : state) {
    const PlaneResult r = ExtractPlanes(Depth(), Intr(), PlaneOptions(), &ws, Frame().bgr);
    init += r.init_ms;
    merge += r.merge_ms;
    refine += r.refine_ms;
    planes = r.planes.size();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["init_ms"] = init / n;
  state.counters["merge_ms"] = merge / n;
  state.counters["refine_ms"] = refine / n;
  state.counters["planes"] = static_cast<double>(planes);
  state.counters["host_probe_ms"] = 0.5 * (probe_before_ms + HostProbeDefaultMs());
}
BENCHMARK(BM_Planes)->Unit(benchmark::kMillisecond);

// The same frame with the merge normal test off (planes.merge_normal_k_sigma = 0): its cost.
void BM_PlanesNoNormalTest(benchmark::State& state) {
  PlaneOptions o;
  o.merge_normal_k_sigma = 0.0;
  PlaneWorkspace ws;
  double merge = 0;
  for (auto _ : state) merge += ExtractPlanes(Depth(), Intr(), o, &ws).merge_ms;
  state.counters["merge_ms"] = merge / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PlanesNoNormalTest)->Unit(benchmark::kMillisecond);

// The same frame with AHC's plain node fits (planes.debias_merge = false): the cost of the
// noise-debiased node fits (the merge phase's counter).
void BM_PlanesPlainNodeFits(benchmark::State& state) {
  PlaneOptions o;
  o.debias_merge = false;
  PlaneWorkspace ws;
  double merge = 0;
  for (auto _ : state) merge += ExtractPlanes(Depth(), Intr(), o, &ws).merge_ms;
  state.counters["merge_ms"] = merge / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PlanesPlainNodeFits)->Unit(benchmark::kMillisecond);

// Plane extraction on the shipped scenes' rendered frames (bench/scene_frames.h: the first 60
// frames of each, noise on), with the front end's default options and depth range: issue 4's
// 20 ms line on the frames the pipeline sees, next to BM_Planes' synthetic room. One iteration
// is one pass over all frames, after an untimed warm-up pass; the counters are per frame over
// every timed pass (median, 95th percentile, maximum; phases as medians). Arguments: the scene
// (bench/scene_frames.h, kScenes) and whether one PlaneWorkspace is kept across frames (1) or
// each call allocates its own (0, as ExtractFrameFeatures calls it).
void BM_PlanesScenes(benchmark::State& state) {
  Intrinsics intr;
  const std::vector<RgbdFrame>& frames = bench::SceneFrames(bench::kScenes[state.range(0)], &intr);
  const FrontendOptions fo;
  std::vector<cv::Mat> depths;
  for (const RgbdFrame& f : frames) {
    depths.push_back(SanitizeDepth(f.depth, fo.min_depth_m, fo.max_depth_m));
  }
  PlaneWorkspace ws;
  PlaneWorkspace* wsp = state.range(1) != 0 ? &ws : nullptr;
  for (size_t i = 0; i < frames.size(); ++i) {
    benchmark::DoNotOptimize(ExtractPlanes(depths[i], intr, fo.planes, wsp, frames[i].rgb));
  }
  std::vector<double> total, init, merge, refine;
  double planes = 0;
  // How fast the host is around the timed passes (core/host_probe.h, as bench_pipeline takes it):
  // on this VM the same code's times swing with it by up to 2x.
  const double probe_before_ms = HostProbeDefaultMs();
  for (auto _ : state) {
    for (size_t i = 0; i < frames.size(); ++i) {
      Timer timer;
      const PlaneResult r = ExtractPlanes(depths[i], intr, fo.planes, wsp, frames[i].rgb);
      total.push_back(timer.ElapsedMs());
      init.push_back(r.init_ms);
      merge.push_back(r.merge_ms);
      refine.push_back(r.refine_ms);
      planes += static_cast<double>(r.planes.size());
    }
  }
  state.counters["host_probe_ms"] = 0.5 * (probe_before_ms + HostProbeDefaultMs());
  state.SetItemsProcessed(static_cast<int64_t>(total.size()));
  state.counters["frames"] = static_cast<double>(frames.size());
  state.counters["frame_median_ms"] = jr::eval::Percentile(total, 50);
  state.counters["frame_p95_ms"] = jr::eval::Percentile(total, 95);
  state.counters["frame_max_ms"] = jr::eval::Percentile(total, 100);
  state.counters["init_median_ms"] = jr::eval::Percentile(init, 50);
  state.counters["merge_median_ms"] = jr::eval::Percentile(merge, 50);
  state.counters["refine_median_ms"] = jr::eval::Percentile(refine, 50);
  state.counters["planes_mean"] = total.empty() ? 0.0 : planes / static_cast<double>(total.size());
}
BENCHMARK(BM_PlanesScenes)
    ->ArgNames({"scene", "workspace"})
    ->ArgsProduct({benchmark::CreateDenseRange(0, bench::kNumScenes - 1, 1), {1, 0}})
    ->Iterations(2)
    ->Unit(benchmark::kMillisecond);

void BM_DepthSegments(benchmark::State& state) {
  const PlaneResult planes = ExtractPlanes(Depth(), Intr(), PlaneOptions());
  size_t n = 0;
  for (auto _ : state) {
    const DepthSegmentResult r =
        ExtractDepthSegments(Depth(), planes.labels, DepthSegmentOptions());
    n = r.pixel_counts.size();
  }
  state.counters["segments"] = static_cast<double>(n);
}
BENCHMARK(BM_DepthSegments)->Unit(benchmark::kMillisecond);

void BM_Vlad(benchmark::State& state) {
  cv::setNumThreads(1);
  FrontendOptions o;
  const FrontendResult fr = ExtractFrameFeatures(Frame().bgr, Frame().depth, Intr(), o);
  const Vocabulary& vocab = Vocab();
  for (auto _ : state) {
    FrameFeatures f = fr.features;
    ComputeSegmentVlads(vocab, "sift", VladOptions(), &f);
    benchmark::DoNotOptimize(f.segments.data());
  }
  state.counters["segments"] = static_cast<double>(fr.features.segments.size());
  state.counters["points"] = static_cast<double>(fr.features.points.size());
}
BENCHMARK(BM_Vlad)->Unit(benchmark::kMillisecond);

void BM_FrontEnd(benchmark::State& state) {
  cv::setNumThreads(1);
  FrontendOptions o;
  o.num_threads = static_cast<int>(state.range(0));
  o.points.upsample = state.range(1) != 0;
  const Vocabulary& vocab = Vocab();
  FrontendTimings t;
  for (auto _ : state) {
    const FrontendResult r = ExtractFrameFeatures(Frame().bgr, Frame().depth, Intr(), o, &vocab);
    t = r.timings;
  }
  state.counters["points_ms"] = t.points_ms;
  state.counters["planes_ms"] = t.planes_ms;
  state.counters["dseg_ms"] = t.depth_segments_ms;
  state.counters["vlad_ms"] = t.vlad_ms;
}
BENCHMARK(BM_FrontEnd)
    ->ArgNames({"threads", "upsample"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace jr

JR_BENCHMARK_MAIN()
