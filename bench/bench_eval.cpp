// Scoring speed (issue 3): a 1000-frame 640x480 run with 1500 labelled points per frame must be
// scored in under 2 s without mask IoU, and mask IoU may add at most 5 ms per frame. The run and
// sequence are synthetic, written once to a temporary folder; the timed part reads every file
// (labels.csv, ground-truth masks, label images) as `jointrecon eval` does.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "bench/tuned_main.h"
#include "core/fs.h"
#include "core/rng.h"
#include "eval/evaluate.h"
#include "eval/run_folder.h"
#include "io/groundtruth.h"
#include "io/tum.h"

namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 1000;
constexpr int kLabelsPerFrame = 1500;

struct BenchData {
  fs::path root;
  fs::path seq_dir, run_dir;
  BenchData() {
    root = fs::temp_directory_path() / ("jr_bench_eval_" + std::to_string(::getpid()));
    seq_dir = root / "seq";
    run_dir = root / "run";
    fs::create_directories(run_dir / "labels");
    fs::create_directories(run_dir / "objects");
    jr::SequenceInfo info;
    info.has_sequence_json = true;
    info.objects.push_back({1, "box", "box", 100});
    jr::SequenceWriter w(seq_dir, info);
    const int W = info.intrinsics.width, H = info.intrinsics.height;
    const cv::Mat bgr(H, W, CV_8UC3, cv::Scalar(90, 90, 90));
    const cv::Mat depth(H, W, CV_16UC1, cv::Scalar(10000));
    std::vector<jr::StampedPose> cam, obj;
    std::ostringstream labels, timings;
    labels << jr::eval::kLabelsHeader << "\n";
    timings << "frame,frontend,registration,total\n";
    jr::Rng rng(1);
    for (int f = 0; f < kFrames; ++f) {
      const double t = 10.0 + f / 30.0;
      const std::string ts = jr::FormatTimestamp(t);
      const int shift = std::max(0, f - 100) % 300;
      const cv::Rect box(100 + shift, 150, 160, 160);
      cv::Mat mask(H, W, CV_16UC1, cv::Scalar(0));
      mask(box).setTo(cv::Scalar(1));
      const jr::Rigid3 wfc(jr::QuatFromRpyDeg(0, 0.1 * f, 0), Eigen::Vector3d(0.002 * f, 0, 0));
      const jr::Rigid3 wfo(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.003 * shift, 0, 1.5));
      w.AddFrame(t, bgr, depth, mask, wfc, {{1, wfo}});
      cam.push_back({t, wfc});
      if (f >= 100) obj.push_back({t, wfc.Inverse() * wfo});
      for (int i = 0; i < kLabelsPerFrame; ++i) {
        const int u = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(W)));
        const int v = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(H)));
        int map = mask.at<uint16_t>(v, u) == 1 && f >= 100 ? 1 : 0;
        if (rng.Uniform() < 0.05) map = 1 - map;
        labels << f << "," << ts << ",point3d," << u << "," << v << ",2,-1," << map << "\n";
      }
      cv::Mat lab(H, W, CV_16UC1, cv::Scalar(0));
      if (f >= 100) lab(box).setTo(cv::Scalar(1));
      cv::imwrite((run_dir / "labels" / jr::eval::LabelImageName(f)).string(), lab,
                  {cv::IMWRITE_PNG_COMPRESSION, 1});
      timings << f << ",100,150,260\n";
    }
    w.Finish();
    jr::WriteFileAtomic(run_dir / "camera.txt", jr::FormatTumTrajectory(cam, ""));
    jr::WriteFileAtomic(run_dir / "objects" / "1.txt", jr::FormatTumTrajectory(obj, ""));
    jr::WriteFileAtomic(run_dir / "labels.csv", labels.str());
    jr::WriteFileAtomic(run_dir / "timings.csv", timings.str());
  }
  ~BenchData() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};

BenchData& Data() {
  static BenchData data;  // written once for all benchmarks of this binary
  return data;
}

void Score(benchmark::State& state, bool iou) {
  BenchData& d = Data();
  const jr::Sequence seq = jr::Sequence::Open(d.seq_dir);
  const jr::GroundTruth gt = jr::LoadGroundTruth(seq);
  jr::eval::EvalOptions opt;
  opt.mask_iou = iou;
  opt.verify_checksum = false;
  for (auto _ : state) {
    const jr::eval::RunFolder run = jr::eval::LoadRunFolder(d.run_dir);
    const jr::eval::EvalResult r = jr::eval::Evaluate(run, seq, gt, opt);
    benchmark::DoNotOptimize(r.metrics);
    if (!r.scorable) state.SkipWithError("not scorable");
  }
  state.counters["frames"] = kFrames;
  state.counters["labels"] = static_cast<double>(kFrames) * kLabelsPerFrame;
}

void BM_ScoreRunWithoutIou(benchmark::State& state) { Score(state, false); }
void BM_ScoreRunWithIou(benchmark::State& state) { Score(state, true); }

// The parts separately: parsing the run folder (labels.csv dominates) and decoding the masks.
void BM_LoadRunFolder(benchmark::State& state) {
  BenchData& d = Data();
  for (auto _ : state) benchmark::DoNotOptimize(jr::eval::LoadRunFolder(d.run_dir));
}

void BM_ParseLabelsCsv(benchmark::State& state) {
  BenchData& d = Data();
  const std::string text = jr::ReadFileToString(d.run_dir / "labels.csv");
  for (auto _ : state) benchmark::DoNotOptimize(jr::eval::ParseLabelsCsv(text, "labels.csv"));
}

void BM_DecodeOneMask(benchmark::State& state) {
  BenchData& d = Data();
  const jr::Sequence seq = jr::Sequence::Open(d.seq_dir);
  const jr::GroundTruth gt = jr::LoadGroundTruth(seq);
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(gt.LoadMask(f, seq.info().intrinsics));
    f = (f + 1) % kFrames;
  }
}

BENCHMARK(BM_ScoreRunWithoutIou)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ScoreRunWithIou)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LoadRunFolder)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ParseLabelsCsv)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_DecodeOneMask)->Unit(benchmark::kMicrosecond);

}  // namespace

JR_BENCHMARK_MAIN()
