// Reliability of `jointrecon run` (issue 10, docs/reliability.md): results do not depend on the
// number of threads, asynchronous bundle adjustment overlaps tracking and merges mid-run, a
// truncated frame mid-sequence is marked lost and the run completes, a full disk is a clear
// error that leaves no run folder, and an existing run folder is never replaced without --force.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <opencv2/core/utility.hpp>

#include "core/error.h"
#include "io/json.h"
#include "io/sequence.h"
#include "io/tum.h"
#include "pipeline/config.h"
#include "pipeline/run.h"
#include "support/test_util.h"
#include "tests/pipeline/pipeline_test_util.h"

namespace jr {
namespace {

namespace fs = std::filesystem;

using test::Bin;
using test::Eval;
using test::RunOn;

// The status column of frames.csv (frame, timestamp, status, ...), one entry per frame.
std::vector<std::string> Statuses(const fs::path& run) {
  std::vector<std::string> out;
  for (const auto& cols : test::CsvRows(run / "frames.csv")) {
    out.push_back(cols.size() > 2 ? cols[2] : "");
  }
  return out;
}

fs::path SeqIn(const fs::path& tmp) { return tmp / "static"; }

std::string RunCmd(const fs::path& seq, const fs::path& out, const std::string& extra = "") {
  return Bin() + " run " + seq.string() + " --out " + out.string() + " --quiet --set vocabulary=" +
         (test::SourceDir() / "scenes/vocab/default_k64.vocab").string() + " " + extra + " 2>&1";
}

class Reliability : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    std::string log;
    const std::string cmd =
        Bin() + " render " + (test::SourceDir() / "scenes" / "static_only.json").string() +
        " --out " + (tmp_->path() / "static").string() + " --frames 12 --force 2>&1";
    ASSERT_EQ(test::RunCommand(cmd, &log), 0) << log;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static fs::path Seq() { return tmp_->path() / "static"; }
  static test::TempDir* tmp_;
};
test::TempDir* Reliability::tmp_ = nullptr;

// One thread (front end sequential, OpenCV's pool of 1) against two (the front end's geometry
// thread, OpenCV's pool of 2). Stated tolerances: the same status for every frame, the same
// number of maps and keyframes, every camera pose within 1 mm and 0.1 degree, ATE within 1 mm.
// Under ThreadSanitizer OpenCV stays at one thread: its pool is TBB, which is not instrumented,
// so TSan would report TBB's own hand-offs (scripts/test-tsan.sh); our threads still vary.
#if defined(__SANITIZE_THREAD__)
constexpr int kOpenCvThreads2 = 1;
#else
constexpr int kOpenCvThreads2 = 2;
#endif

TEST_F(Reliability, OneAndTwoThreadsGiveTheSameMetricsWithinTolerance) {
  const int threads_before = cv::getNumThreads();
  cv::setNumThreads(1);
  const fs::path one = tmp_->path() / "threads1", two = tmp_->path() / "threads2";
  const RunSummary s1 = RunOn(Seq(), one, {"frontend.num_threads=1"});
  cv::setNumThreads(kOpenCvThreads2);
  const RunSummary s2 = RunOn(Seq(), two, {"frontend.num_threads=2"});
  cv::setNumThreads(threads_before);
  EXPECT_EQ(LoadJsonFile(one / "config.json")["frontend"]["num_threads"], 1);
  EXPECT_EQ(LoadJsonFile(two / "config.json")["frontend"]["num_threads"], 2);
  EXPECT_EQ(s1.ok, s2.ok);
  EXPECT_EQ(s1.maps, s2.maps);
  EXPECT_EQ(Statuses(one), Statuses(two));
  const auto t1 = ReadTumTrajectory(one / "camera.txt"), t2 = ReadTumTrajectory(two / "camera.txt");
  ASSERT_EQ(t1.size(), t2.size());
  ASSERT_GE(t1.size(), 10u);
  for (size_t i = 0; i < t1.size(); ++i) {
    EXPECT_DOUBLE_EQ(t1[i].timestamp, t2[i].timestamp);
    const Rigid3 d = t1[i].pose.Inverse() * t2[i].pose;
    EXPECT_LT(d.translation.norm(), 1e-3) << "frame " << i;
    EXPECT_LT(RotationAngle(d) * 180 / M_PI, 0.1) << "frame " << i;
  }
  const Json m1 = Eval(one, Seq()), m2 = Eval(two, Seq());
  EXPECT_NEAR(m1["camera"]["ate_rmse_m"].get<double>(), m2["camera"]["ate_rmse_m"].get<double>(),
              1e-3);
  EXPECT_EQ(m1["camera"]["coverage"], m2["camera"]["coverage"]);
  ASSERT_EQ(m1["maps"].size(), m2["maps"].size());
  EXPECT_EQ(test::ReadFile(one / "map_stats.csv").size() > 0, true);
  EXPECT_LT(m1["camera"]["ate_rmse_m"].get<double>(), 0.01) << "both runs must also be good";
}

// BA async on a rendered sequence with a keyframe every frame or two: a job submitted at the end
// of one frame is merged at the start of a later one, so tracking ran while it was adjusted.
// At normal priority: at the default low priority a worker that finds both cores busy (another
// test beside this one) may finish only after the 12 frames, which is allowed.
TEST_F(Reliability, AsyncBundleAdjustmentOverlapsTrackingAndMergesMidRun) {
  const fs::path run = tmp_->path() / "async";
  const RunSummary s = RunOn(
      Seq(), run,
      {"ba.mode=async", "ba.async_priority=normal", "mapping.keyframes.min_translation_m=0.005",
       "mapping.keyframes.min_rotation_deg=0.5"});
  EXPECT_EQ(s.ok, 12);
  int mid_run = 0;
  for (const std::string& e : s.events) {
    int frame = -1;
    if (std::sscanf(e.c_str(), "ba merged map 0 at frame %d", &frame) == 1 && frame > 0 &&
        frame < 11) {
      ++mid_run;
    }
  }
  EXPECT_GE(mid_run, 1) << "no asynchronous result was merged while the sequence was tracked";
  EXPECT_EQ(LoadJsonFile(run / "config.json")["ba"]["mode"], "async");
  const Json m = Eval(run, Seq());
  EXPECT_LT(m["camera"]["ate_rmse_m"].get<double>(), 0.01);
}

// Half a PNG (a copy cut off mid-file, as a crashed writer or a full disk leaves it) in the
// middle of the sequence, rgb of one frame and depth of another: through the CLI, the run
// completes with exit 0 and both frames are lost with a reason naming the file.
TEST_F(Reliability, TruncatedFramesMidSequenceAreLostAndTheRunCompletes) {
  const fs::path seq = tmp_->path() / "truncated";
  fs::copy(Seq(), seq, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const Sequence s = Sequence::Open(seq);
  for (const fs::path& p : {seq / s.frame(4).rgb_path, seq / s.frame(7).depth_path}) {
    const std::string png = test::ReadFile(p);
    test::WriteFile(p, png.substr(0, png.size() / 2));
  }
  const fs::path run = tmp_->path() / "truncated_run";
  std::string log;
  ASSERT_EQ(test::RunCommand(RunCmd(seq, run), &log), 0) << log;
  const auto st = Statuses(run);
  ASSERT_EQ(st.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(st[static_cast<size_t>(i)], i == 4 || i == 7 ? "lost" : "ok") << "frame " << i;
  }
  const std::string frames = test::ReadFile(run / "frames.csv");
  EXPECT_NE(frames.find(s.frame(4).rgb_path), std::string::npos) << frames;
  EXPECT_NE(frames.find(s.frame(7).depth_path), std::string::npos) << frames;
  EXPECT_TRUE(fs::exists(run / "camera.txt"));
}

// An existing run folder: `jointrecon run` refuses (exit 1, the folder and --force named) and
// leaves it byte for byte; with --force it is replaced by a complete run.
TEST_F(Reliability, AnExistingRunFolderIsNeverReplacedWithoutForce) {
  const fs::path run = tmp_->path() / "existing";
  fs::create_directories(run);
  test::WriteFile(run / "precious.txt", "keep me");
  std::string log;
  EXPECT_EQ(test::RunCommand(RunCmd(Seq(), run, "--frames 2"), &log), 1) << log;
  EXPECT_NE(log.find(run.string()), std::string::npos) << log;
  EXPECT_NE(log.find("--force"), std::string::npos) << log;
  EXPECT_EQ(test::ReadFile(run / "precious.txt"), "keep me");
  EXPECT_FALSE(fs::exists(run / "frames.csv"));
  ASSERT_EQ(test::RunCommand(RunCmd(Seq(), run, "--frames 2 --force"), &log), 0) << log;
  EXPECT_FALSE(fs::exists(run / "precious.txt"));
  EXPECT_TRUE(fs::exists(run / "frames.csv"));
}

// Disk full, simulated with RLIMIT_FSIZE (8 KiB per file): `jointrecon run` and `jointrecon
// render` must fail and leave no output folder (whole or absent); the hidden .partial-* staging
// folder of a process killed by the signal may stay. With SIGXFSZ ignored a write past the limit
// would fail with EFBIG, but the LLVM inside Mesa (linked into the CLI) installs its own SIGXFSZ
// handler and re-raises it, so here the process dies of the signal; the clear error is checked on
// a really full filesystem (ENOSPC, no signal) by DiskFullOnASmallTmpfsIsAClearError below.
void FailWithFullDisk(const fs::path& tmp, bool expect_clear_error) {
  const std::string limit = "trap '' XFSZ; ulimit -f 8; ";
  const fs::path run = tmp / "full_run", seq = tmp / "full_seq";
  std::string log;
  const int rc_run = test::RunCommand(
      "bash -c '" + limit + "exec " + RunCmd(SeqIn(tmp), run, "--frames 3") + "'", &log);
  EXPECT_NE(rc_run, 0) << log;
  if (expect_clear_error) {
    EXPECT_EQ(rc_run, 1) << log;
    EXPECT_NE(log.find("File too large"), std::string::npos) << log;
    EXPECT_NE(log.find(run.string()), std::string::npos) << "names the file: " << log;
  }
  EXPECT_FALSE(fs::exists(run)) << "a run folder was left by a failed run";
  const std::string render = Bin() + " render " +
                             (test::SourceDir() / "scenes" / "static_only.json").string() +
                             " --out " + seq.string() + " --frames 2 2>&1";
  const int rc_render = test::RunCommand("bash -c '" + limit + "exec " + render + "'", &log);
  EXPECT_NE(rc_render, 0) << log;
  if (expect_clear_error) {
    EXPECT_EQ(rc_render, 1) << log;
    EXPECT_NE(log.find("File too large"), std::string::npos) << log;
    EXPECT_NE(log.find(seq.string()), std::string::npos) << "names the file: " << log;
  }
  EXPECT_FALSE(fs::exists(seq)) << "a sequence folder was left by a failed render";
  // A process killed by a signal cannot remove its staging folder: a hidden .partial-* sibling
  // may stay (the next run with --force replaces the output; the staging name is never a result).
  // Anything else named after the outputs would be a half-written result.
  for (const auto& e : fs::directory_iterator(tmp)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(".partial-", 0) == 0) continue;
    EXPECT_EQ(name.find("full_"), std::string::npos) << "left behind: " << e.path();
  }
}

TEST_F(Reliability, DiskFullLeavesNoOutputFolder) { FailWithFullDisk(tmp_->path(), false); }
// A really full disk: a 16 KiB tmpfs mounted in a private mount namespace (`unshare -rm`: no
// mount is left behind and no root is needed where user namespaces are allowed). `run` and
// `render` into it must exit 1 with a message naming the file and the full disk, and leave the
// filesystem empty (the staging folder is removed on the error path).
TEST_F(Reliability, DiskFullOnASmallTmpfsIsAClearError) {
  const fs::path mnt = tmp_->path() / "tmpfs";
  fs::create_directories(mnt);
  std::string probe;
  if (test::RunCommand(
          "unshare -rm sh -c 'mount -t tmpfs -o size=16k tmpfs " + mnt.string() + "' 2>&1",
          &probe) != 0)
    GTEST_SKIP() << "cannot mount a tmpfs in a private namespace here: " << probe;
  const fs::path run = mnt / "run", seq = mnt / "seq";
  const std::string render = Bin() + " render " +
                             (test::SourceDir() / "scenes" / "static_only.json").string() +
                             " --out " + seq.string() + " --frames 2 --quiet 2>&1";
  const std::string script = "mount -t tmpfs -o size=16k tmpfs " + mnt.string() + " || exit 9; " +
                             RunCmd(SeqIn(tmp_->path()), run, "--frames 3") +
                             "; echo \"rc_run=$?\"; " + render + "; echo \"rc_render=$?\"; " +
                             "echo left:; ls -A " + mnt.string();
  std::string log;
  ASSERT_EQ(test::RunCommand("unshare -rm bash -c '" + script + "' 2>&1", &log), 0) << log;
  EXPECT_NE(log.find("rc_run=1"), std::string::npos) << log;
  EXPECT_NE(log.find("rc_render=1"), std::string::npos) << log;
  // Both name the file under their output's staging folder and say the disk is full.
  EXPECT_NE(log.find(".partial-run"), std::string::npos) << log;
  EXPECT_NE(log.find(".partial-seq"), std::string::npos) << log;
  std::string lower = log;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  size_t full = 0;
  for (size_t at = lower.find("no space left on device"); at != std::string::npos;
       at = lower.find("no space left on device", at + 1))
    ++full;
  EXPECT_GE(full, 2u) << log;
  // Nothing is left on the full filesystem: no run or sequence folder, whole or partial.
  const std::string left = log.substr(log.find("left:") + 5);
  EXPECT_EQ(left.find_first_not_of(" \n"), std::string::npos) << "left behind:" << left;
}

}  // namespace
}  // namespace jr
