// End-to-end pipeline speed per shipped scene (issues 6 and 9, "Speed and memory"): frames per
// second at 640x480 with the default config and the fast preset, BA async and sync, one and two
// threads (frontend.num_threads and OpenCV's pool, cv::setNumThreads). Counters: fps (wall),
// ms per frame median / p95 (wall time of each ProcessFrame call, which the next frame's front
// end overlaps: overlap_frontend), per-stage median / p95 ms, CPU ms per frame (user + system of
// the whole process, so the BA thread counts), and rss_growth_mb (the largest resident set after a
// frame minus the resident set before the first, i.e. what the pipeline holds; the frames of
// every scene are already in memory). The scenes' frames come from bench/scene_frames.h (rendered
// once, loaded into memory before timing; JR_BENCH_FRAMES=N limits the frames per scene).
//   JR_BENCH_SET="k=v k=v" adds config overrides (as `jointrecon run --set`) to every BM_Pipeline
//   variant, for A/B measurements of an option.
// The per-stage benchmarks of the mapping side (BM_Lift3d, BM_Classification, BM_MapUpdate,
// BM_BundleAdjustmentSolve) work on the maps the pipeline built over the first frames of
// paper_scene2_robot_toy (BA off while building), so they time the real inputs of those stages.
// Arguments: scene index, preset (0 default, 1 fast, 2 default with 1000 SIFT keypoints instead
// of 2000, 3 ORB instead of SIFT with scenes/vocab/orb_k64.vocab), BA (0 async, 1 sync),
// threads (1 or 2).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/core/utility.hpp>

#include "bench/scene_frames.h"
#include "bench/tuned_main.h"
#include "core/host_probe.h"
#include "core/strings.h"
#include "core/timer.h"
#include "eval/stats.h"
#include "frontend/depth_util.h"
#include "frontend/frontend.h"
#include "frontend/points.h"
#include "io/sequence.h"
#include "pipeline/config.h"
#include "pipeline/pipeline.h"
#include "support/test_util.h"

namespace {

using jr::bench::kScenes;

const std::vector<jr::RgbdFrame>& Frames(const std::string& scene, jr::Intrinsics* intr) {
  return jr::bench::SceneFrames(scene, intr);
}

double CpuSeconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double RssMb() {
  std::ifstream in("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  in >> pages_total >> pages_resident;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
         (1024.0 * 1024.0);
}

void BM_Pipeline(benchmark::State& state) {
  const std::string scene = kScenes[state.range(0)];
  const int preset = static_cast<int>(state.range(1));
  const bool sync = state.range(2) != 0;
  const int threads = static_cast<int>(state.range(3));
  jr::Intrinsics intr;
  const auto& frames = Frames(scene, &intr);
  std::vector<std::string> sets = {sync ? "ba.mode=sync" : "ba.mode=async",
                                   "frontend.num_threads=" + std::to_string(threads)};
  if (preset == 1) {
    for (const std::string& kv : jr::FastPresetSets()) sets.push_back(kv);
  }
  if (preset == 2) sets.push_back("frontend.points.max_features=1000");
  if (preset == 3) sets.push_back("frontend.points.detector=orb");
  if (const char* extra = std::getenv("JR_BENCH_SET")) {
    for (const std::string_view kv : jr::SplitWhitespace(extra)) sets.emplace_back(kv);
  }
  jr::ResolvedConfig rc = jr::ResolvePipelineConfig("", sets);
  const jr::Vocabulary vocab =
      jr::LoadVocabulary(jr::test::SourceDir() / (preset == 3 ? "scenes/vocab/orb_k64.vocab"
                                                              : "scenes/vocab/default_k64.vocab"));
  const int threads_before = cv::getNumThreads();
  cv::setNumThreads(threads);
  std::map<std::string, std::vector<double>> stage_ms;
  std::vector<double> frame_ms, finish_ms;
  int64_t processed = 0;
  double cpu_s = 0.0, rss_growth = 0.0;
  // How fast the host is around this benchmark (core/host_probe.h, outside the timed loop):
  // scripts/perf-gate.py scales fps by it, as `jointrecon compare` does for runs.
  const double probe_before_ms = jr::HostProbeDefaultMs();
  const jr::HostCpuTicks ticks_before = jr::ReadHostCpuTicks();
  for (auto _ : state) {
    const double rss0 = RssMb(), cpu0 = CpuSeconds();
    jr::Pipeline pipe(rc.options, intr, &vocab, 0);
    // As `jointrecon run` drives it: each call announces the next frame, whose front end then
    // overlaps this frame's registration and mapping (overlap_frontend).
    auto loader = [&frames](size_t j) -> jr::FrameLoader {
      if (j >= frames.size()) return {};
      return [&frames, j] { return jr::FrameImages{frames[j].rgb, frames[j].depth}; };
    };
    for (size_t i = 0; i < frames.size(); ++i) {
      const jr::Timer t_frame;
      const jr::FrameOutput out = pipe.ProcessFrame(static_cast<int>(i), i / 30.0, loader(i),
                                                    static_cast<int>(i + 1), loader(i + 1));
      frame_ms.push_back(t_frame.ElapsedMs());  // wall: with the overlap, less than the stages' sum
      for (const auto& [name, ms] : out.timings_ms) stage_ms[name].push_back(ms);
      rss_growth = std::max(rss_growth, RssMb() - rss0);
      ++processed;
    }
    const jr::Timer finish;
    pipe.Finish();
    finish_ms.push_back(finish.ElapsedMs());
    cpu_s += CpuSeconds() - cpu0;
  }
  const double steal_pct = jr::StealPercent(ticks_before, jr::ReadHostCpuTicks());
  const double probe_after_ms = jr::HostProbeDefaultMs();
  cv::setNumThreads(threads_before);
  state.SetLabel(scene +
                 (preset == 1   ? " fast"
                  : preset == 2 ? " 1000kp"
                  : preset == 3 ? " orb"
                                : " default") +
                 (sync ? " sync" : " async") + " " + std::to_string(threads) + "t");
  const double n = static_cast<double>(std::max<int64_t>(1, processed));
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(processed), benchmark::Counter::kIsRate);
  state.counters["frame_median_ms"] = jr::eval::Percentile(frame_ms, 50);
  state.counters["frame_p95_ms"] = jr::eval::Percentile(frame_ms, 95);
  state.counters["cpu_ms_per_frame"] = 1000.0 * cpu_s / n;
  state.counters["rss_growth_mb"] = rss_growth;
  state.counters["host_probe_ms"] = 0.5 * (probe_before_ms + probe_after_ms);
  state.counters["host_probe_version"] = jr::kHostProbeVersion;
  state.counters["cpu_steal_pct"] = steal_pct;  // -1: unknown
  // Pipeline::Finish(): waiting for a running async BA, then the final BA of every map.
  state.counters["finish_ms"] = jr::eval::Percentile(finish_ms, 50);
  for (const auto& [name, v] : stage_ms) {
    state.counters[name + "_median_ms"] = jr::eval::Percentile(v, 50);
    state.counters[name + "_p95_ms"] = jr::eval::Percentile(v, 95);
  }
}

// The state the stage benchmarks share: the pipeline's maps after the first kBuildFrames frames of
// paper_scene2_robot_toy (default config, BA off, so the maps are not adjusted yet), and the
// front-end output of the next frame.
constexpr int kBuildFrames = 30;
struct StageInputs {
  jr::Intrinsics intr;
  jr::PipelineOptions options;
  std::vector<jr::Map> maps;
  jr::Rigid3 world_from_last_camera;
  jr::FrameFeatures next;  // frame kBuildFrames
  cv::Mat next_depth;      // sanitised, metres
};
const StageInputs& Inputs() {
  static const StageInputs in = [] {
    StageInputs s;
    const auto& frames = Frames("paper_scene2_robot_toy", &s.intr);
    const int build = std::min<int>(kBuildFrames, static_cast<int>(frames.size()) - 1);
    s.options = jr::ResolvePipelineConfig("", {"ba.mode=off"}).options;
    const jr::Vocabulary vocab =
        jr::LoadVocabulary(jr::test::SourceDir() / "scenes/vocab/default_k64.vocab");
    jr::Pipeline pipe(s.options, s.intr, &vocab, 0);
    for (int i = 0; i < build; ++i) {
      const jr::FrameOutput out = pipe.ProcessFrame(i, i / 30.0, frames[i].rgb, frames[i].depth);
      if (out.world_from_camera) s.world_from_last_camera = *out.world_from_camera;
    }
    s.maps = pipe.maps();
    s.next = jr::ExtractFrameFeatures(frames[build].rgb, frames[build].depth, s.intr,
                                      s.options.frontend, &vocab)
                 .features;
    s.next_depth = jr::SanitizeDepth(frames[build].depth, s.options.frontend.min_depth_m,
                                     s.options.frontend.max_depth_m);
    return s;
  }();
  return in;
}

// 3D lifting alone: the robust depth look-up and back-projection of every keypoint of a frame.
void BM_Lift3d(benchmark::State& state) {
  const StageInputs& in = Inputs();
  const jr::PointOptions& po = in.options.frontend.points;
  int lifted = 0;
  for (auto _ : state) {
    lifted = 0;
    for (const jr::PointMeasurement& p : in.next.points) {
      const float z = jr::RobustDepth(in.next_depth, p.uv.x(), p.uv.y(), po);
      if (z > 0.f) {
        const Eigen::Vector3d x = in.intr.Backproject(p.uv.x(), p.uv.y(), z);
        benchmark::DoNotOptimize(x);
        ++lifted;
      }
    }
  }
  state.counters["keypoints"] = static_cast<double>(in.next.points.size());
  state.counters["lifted"] = lifted;
}
BENCHMARK(BM_Lift3d)->Unit(benchmark::kMicrosecond);

// Algorithm 1 on one frame: one object claims its matched segments plus every other point of the
// frame's first half as registration inliers (a worst case for the claim look-ups).
void BM_Classification(benchmark::State& state) {
  const StageInputs& in = Inputs();
  jr::ObjectClaims claim;
  claim.map = 1;
  claim.success = true;
  for (int s = 0; s < static_cast<int>(in.next.segments.size()); s += 3)
    claim.matched_segments.push_back(s);
  for (int i = 0; i < static_cast<int>(in.next.points.size()) / 2; i += 2)
    claim.point_inliers.push_back(i);
  claim.num_inliers = static_cast<int>(claim.point_inliers.size());
  const std::vector<jr::ObjectClaims> claims = {claim};
  int to_object = 0;
  for (auto _ : state) {
    const jr::Classification c = jr::ClassifyMeasurements(in.next, true, claims);
    to_object = static_cast<int>(std::count(c.point_map.begin(), c.point_map.end(), 1));
    benchmark::DoNotOptimize(to_object);
  }
  state.counters["points"] = static_cast<double>(in.next.points.size());
  state.counters["to_object"] = to_object;
}
BENCHMARK(BM_Classification)->Unit(benchmark::kMicrosecond);

// Runs `stage` on a fresh copy of the static map per iteration; copying and freeing are not timed.
template <typename Stage>
void TimeOnCopiesOfTheStaticMap(benchmark::State& state, const StageInputs& in, Stage&& stage) {
  for (auto _ : state) {
    state.PauseTiming();
    auto map = std::make_unique<jr::Map>(in.maps.at(0));
    state.ResumeTiming();
    stage(map.get());
    state.PauseTiming();
    map.reset();
    state.ResumeTiming();
  }
}

// A new keyframe of the static map from the next frame: every 3D point and plane of the frame
// becomes a landmark (no matches given, the most work UpdateMap does), segments and VLADs copied.
void BM_MapUpdate(benchmark::State& state) {
  const StageInputs& in = Inputs();
  jr::MapUpdateInput u;
  u.frame = kBuildFrames;
  u.timestamp = kBuildFrames / 30.0;
  u.map_from_camera = in.world_from_last_camera;
  u.features = &in.next;
  u.camera = &in.intr;
  for (int i = 0; i < static_cast<int>(in.next.points.size()); ++i)
    if (in.next.points[i].has_depth) u.points.push_back(i);
  for (int i = 0; i < static_cast<int>(in.next.planes.size()); ++i) u.planes.push_back(i);
  u.force_keyframe = true;
  jr::MapUpdateResult r;
  TimeOnCopiesOfTheStaticMap(state, in,
                             [&](jr::Map* map) { r = jr::UpdateMap(map, u, in.options.mapping); });
  state.counters["new_points"] = r.new_points;
  state.counters["new_planes"] = r.new_planes;
}
BENCHMARK(BM_MapUpdate)->Unit(benchmark::kMicrosecond);

// One bundle adjustment solve of the static map (sync mode, the default BA options).
void BM_BundleAdjustmentSolve(benchmark::State& state) {
  const StageInputs& in = Inputs();
  jr::BundleAdjustmentOptions ba = in.options.ba;
  ba.mode = "sync";
  jr::BundleAdjustmentResult r;
  TimeOnCopiesOfTheStaticMap(state, in,
                             [&](jr::Map* map) { r = jr::BundleAdjust(map, in.intr, ba); });
  state.counters["keyframes"] = r.keyframes;
  state.counters["points"] = r.points;
  state.counters["planes"] = r.planes;
  state.counters["residuals"] = r.residuals;
  state.counters["iterations"] = r.iterations;
  state.counters["success"] = r.success ? 1 : 0;
}
BENCHMARK(BM_BundleAdjustmentSolve)->Unit(benchmark::kMillisecond);

// Every scene: default and fast preset with BA async and two threads (the configuration of the
// fps targets), the default preset with BA sync and with one thread, with 1000 keypoints, and
// ORB instead of SIFT.
void Variants(benchmark::internal::Benchmark* b) {
  for (int s = 0; s < 6; ++s) {
    b->Args({s, 0, 0, 2});
    b->Args({s, 1, 0, 2});
    b->Args({s, 0, 1, 2});
    b->Args({s, 0, 0, 1});
    b->Args({s, 2, 0, 2});
    b->Args({s, 3, 0, 2});
  }
}
BENCHMARK(BM_Pipeline)->Apply(Variants)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

JR_BENCHMARK_MAIN()
