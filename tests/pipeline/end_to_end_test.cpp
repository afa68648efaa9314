// End to end: a shipped scene rendered by `jointrecon render`, the pipeline run through the
// library (RunPipeline, what `jointrecon run` calls), the run folder scored by `jointrecon eval`.
// Also: determinism under BA sync, and per-frame bad input that must not stop the run.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/error.h"
#include "core/host_probe.h"
#include "io/groundtruth.h"
#include "io/json.h"
#include "io/sequence.h"
#include "io/tum.h"
#include "pipeline/config.h"
#include "pipeline/pipeline.h"
#include "pipeline/run.h"
#include "support/test_util.h"
#include "tests/pipeline/pipeline_test_util.h"

namespace jr {
namespace {

namespace fs = std::filesystem;

using test::Bin;
using test::CsvRows;
using test::Eval;
using test::RunOn;

// The photometric check off (on by default, registration.photometric_verification): the runs
// that measure one relocalisation mechanism of the inlier bars (plane pairs, all views, the
// recent-static rule, descriptor distance), which the check would otherwise decide first.
const char kInlierBarsOnly[] = "registration.photometric_verification=false";

// seed < 0: the scene's own noise and texture seed.
void Render(const std::string& scene, int frames, const fs::path& out, int seed = -1) {
  std::string log;
  const std::string cmd = Bin() + " render " +
                          (test::SourceDir() / "scenes" / (scene + ".json")).string() + " --out " +
                          out.string() + " --frames " + std::to_string(frames) +
                          (seed >= 0 ? " --seed " + std::to_string(seed) : "") + " --force 2>&1";
  ASSERT_EQ(test::RunCommand(cmd, &log), 0) << log;
}

// Every file of run folder `a` but `skip` (paths relative to it) exists in `b` with the same
// bytes; a run folder of the 10-frame render has more than 15 such files.
void ExpectSameFiles(const fs::path& a, const fs::path& b, const std::set<fs::path>& skip) {
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    if (skip.count(rel)) continue;
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(test::ReadFile(e.path()), test::ReadFile(b / rel)) << rel;
    ++compared;
  }
  EXPECT_GT(compared, 15);
}

class EndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    Render("static_only", 10, tmp_->path() / "static");
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static test::TempDir* tmp_;
};
test::TempDir* EndToEnd::tmp_ = nullptr;

TEST_F(EndToEnd, StaticOnlyHasNoObjectMapAndSmallAte) {
  const fs::path seq = tmp_->path() / "static", run = tmp_->path() / "run";
  const RunSummary s = RunOn(seq, run);
  EXPECT_EQ(s.frames, 10);
  EXPECT_EQ(s.ok, 10);
  EXPECT_EQ(s.maps, 1) << "no object map on a static scene";
  for (const char* f : {"config.json", "frames.csv", "camera.txt", "keyframes/0.txt", "labels.csv",
                        "labels/000000.png", "labels/000009.png", "map_stats.csv", "timings.csv",
                        "landmarks.csv", "maps/0.ply", "runtime.json"}) {
    EXPECT_TRUE(fs::exists(run / f)) << f;
  }
  const Json cfg = LoadJsonFile(run / "config.json");
  EXPECT_EQ(cfg["seed"], 5);
  EXPECT_EQ(cfg["sequence"]["checksum"], Sequence::Open(seq).Checksum());
  EXPECT_EQ(cfg["ba"]["mode"], "sync");
  const Json m = Eval(run, seq);
  EXPECT_LT(m["camera"]["ate_rmse_m"].get<double>(), 0.01);
  EXPECT_GE(m["camera"]["coverage"].get<double>(), 1.0);
  EXPECT_EQ(m["maps"].size(), 1u);
  EXPECT_LT(m["maps"][0]["contamination"].get<double>(), 0.01);
  // The host probe around the run (core/host_probe.h) reaches the runtime metrics.
  const Json rt = LoadJsonFile(run / "runtime.json");
  EXPECT_GT(rt["host_probe_ms"].get<double>(), 0.0);
  EXPECT_EQ(m["runtime"]["host_probe_ms"], rt["host_probe_ms"]);
  EXPECT_EQ(m["runtime"]["host_probe_version"], kHostProbeVersion);
#ifdef __linux__
  ASSERT_TRUE(rt["cpu_steal_pct"].is_number()) << "/proc/stat is readable";
  EXPECT_GE(rt["cpu_steal_pct"].get<double>(), 0.0);
  EXPECT_LE(rt["cpu_steal_pct"].get<double>(), 100.0);
  EXPECT_EQ(m["runtime"]["cpu_steal_pct"], rt["cpu_steal_pct"]);
#endif
}

TEST_F(EndToEnd, SyncRunsAreByteIdenticalExceptTimings) {
  const fs::path seq = tmp_->path() / "static";
  const fs::path a = tmp_->path() / "det_a", b = tmp_->path() / "det_b";
  RunOn(seq, a);  // RunOn runs with ba.mode=sync
  RunOn(seq, b);
  ExpectSameFiles(a, b, {"timings.csv", "runtime.json"});
}

// overlap_frontend (the default): each frame's front end runs on the prefetch worker during the
// previous frame's registration and mapping. The run is the same as frame by frame.
TEST_F(EndToEnd, OverlappedFrontEndWritesTheSameRunAsFrameByFrame) {
  const fs::path seq = tmp_->path() / "static";
  const fs::path a = tmp_->path() / "overlap_on", b = tmp_->path() / "overlap_off";
  RunOn(seq, a);
  RunOn(seq, b, {"overlap_frontend=false"});
  ExpectSameFiles(a, b, {"timings.csv", "runtime.json", "config.json"});
}

// The prefetch contract of Pipeline::ProcessFrame with a next frame: the announced frame's error
// is thrown by the call for that frame (not by the one that announced it), and a prefetch of a
// frame that is not asked for next is dropped, that frame's own loader used instead.
TEST_F(EndToEnd, APrefetchedFrameErrorBelongsToItsOwnCallAndAnUnclaimedPrefetchIsDropped) {
  const Sequence s = Sequence::Open(tmp_->path() / "static");
  PipelineOptions o = ResolvePipelineConfig("", {"ba.mode=off"}).options;
  const Vocabulary vocab = LoadVocabulary(test::SourceDir() / "scenes/vocab/default_k64.vocab");
  Pipeline pipe(o, s.info().intrinsics, &vocab, 5);
  std::array<std::atomic<int>, 6> loads{};  // per frame, calls of its loader (either thread)
  auto load = [&s, &loads](int j) -> FrameLoader {
    return [&s, &loads, j] {
      ++loads[static_cast<size_t>(j)];
      const RgbdFrame r = s.Load(j);
      return FrameImages{r.rgb, r.depth};
    };
  };
  const FrameLoader unreadable = []() -> FrameImages { throw Error("frame 1 is unreadable"); };
  EXPECT_EQ(pipe.ProcessFrame(0, 0.0, load(0), 1, unreadable).status, "ok");
  try {
    pipe.ProcessFrame(1, 1 / 30.0, load(1), 2, load(2));
    ADD_FAILURE() << "frame 1's prefetch error was not thrown";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 1 is unreadable"), std::string::npos) << e.what();
  }
  pipe.SkipFrame(1, 1 / 30.0, "unreadable input");  // what `jointrecon run` does with it
  EXPECT_EQ(loads[1], 0);                           // taken from the prefetch, not loaded again
  EXPECT_EQ(loads[2], 0);                           // frame 1 failed before announcing frame 2
  EXPECT_EQ(pipe.ProcessFrame(2, 2 / 30.0, load(2), 3, load(3)).status, "ok");
  EXPECT_EQ(loads[2], 1);
  // Frame 3 was announced but frame 4 comes next: frame 3's prefetch is dropped.
  const FrameOutput f4 = pipe.ProcessFrame(4, 4 / 30.0, load(4), 5, load(5));
  EXPECT_EQ(f4.status, "ok");
  EXPECT_TRUE(f4.world_from_camera.has_value());
  EXPECT_EQ(loads[3], 1);
  EXPECT_EQ(loads[4], 1);
  pipe.Finish();  // drops the prefetch of frame 5
  EXPECT_EQ(loads[5], 1);
}

// BA async: a worker thread per map adjusts snapshots while tracking goes on; results merge at
// frame boundaries and each merge is logged as an event. At normal priority, as in
// Reliability.AsyncBundleAdjustmentOverlapsTrackingAndMergesMidRun.
TEST_F(EndToEnd, AsyncBundleAdjustmentMergesAndKeepsTracking) {
  const fs::path seq = tmp_->path() / "static", run = tmp_->path() / "async";
  const RunSummary s = RunOn(
      seq, run,
      {"ba.mode=async", "ba.async_priority=normal", "mapping.keyframes.min_translation_m=0.01"});
  EXPECT_EQ(s.ok, 10);
  int merges = 0;
  for (const std::string& e : s.events) merges += e.rfind("ba merged map 0 at frame", 0) == 0;
  EXPECT_GE(merges, 1);
  const Json m = Eval(run, seq);
  EXPECT_LT(m["camera"]["ate_rmse_m"].get<double>(), 0.01);
}

TEST_F(EndToEnd, BadFramesAreRecordedAndTheRunGoesOn) {
  const fs::path src = tmp_->path() / "static", seq = tmp_->path() / "broken";
  fs::copy(src, seq, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const Sequence s = Sequence::Open(seq);
  test::WriteFile(seq / s.frame(3).rgb_path, "not a png");  // unreadable
  cv::imwrite((seq / s.frame(5).depth_path).string(),
              cv::Mat(10, 10, CV_16UC1, cv::Scalar(5000)));  // wrong size
  cv::imwrite((seq / s.frame(7).rgb_path).string(),
              cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0)));
  cv::imwrite((seq / s.frame(7).depth_path).string(),
              cv::Mat(480, 640, CV_16UC1, cv::Scalar(0)));  // no features
  const fs::path run = tmp_->path() / "broken_run";
  const RunSummary sum = RunOn(seq, run);
  EXPECT_EQ(sum.frames, 10);
  EXPECT_EQ(sum.skipped, 0);
  EXPECT_EQ(sum.lost, 3);
  EXPECT_EQ(sum.ok, 7);
  const std::string frames = test::ReadFile(run / "frames.csv");
  EXPECT_NE(frames.find("3,0.100000,lost,unreadable input: "), std::string::npos) << frames;
  EXPECT_NE(frames.find("5,0.166667,lost,"), std::string::npos) << frames;
  EXPECT_NE(frames.find("7,0.233333,lost,no features"), std::string::npos) << frames;
}

TEST(EndToEndErrors, MissingSequenceIsAClearError) {
  try {
    Sequence::Open("/no/such/sequence");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/sequence"), std::string::npos);
  }
  std::string log;
  EXPECT_EQ(test::RunCommand(Bin() + " run /no/such/sequence --out /tmp/jr_never 2>&1", &log), 1)
      << log;
}

// The landmarks of the static map (RUN/landmarks.csv, map 0) of `kind` ("point", "plane", or ""
// for both) created from a pixel that shows ground-truth instance `gt_id` in SEQ's mask of
// their first frame, and with first_frame in [first, last].
int StaticLandmarksOn(const fs::path& run, const fs::path& seq, int gt_id, const std::string& kind,
                      int first = 0, int last = 1 << 30) {
  const Sequence sequence = Sequence::Open(seq);
  const GroundTruth gt = LoadGroundTruth(sequence);
  std::map<int, cv::Mat> masks;
  int n = 0;
  for (const auto& cells : CsvRows(run / "landmarks.csv")) {
    if (cells.size() < 6 || cells[0] != "0" || (!kind.empty() && cells[2] != kind)) continue;
    const int frame = std::stoi(cells[3]);
    if (frame < first || frame > last) continue;
    if (!masks.count(frame)) masks[frame] = gt.LoadMask(frame, sequence.info().intrinsics);
    const cv::Mat& m = masks[frame];
    const int u = static_cast<int>(std::lround(std::stod(cells[4])));
    const int v = static_cast<int>(std::lround(std::stod(cells[5])));
    if (u >= 0 && v >= 0 && u < m.cols && v < m.rows) n += m.at<uint16_t>(v, u) == gt_id;
  }
  return n;
}

// True when the run's events include one containing `text`.
bool HasEvent(const RunSummary& s, const std::string& text) {
  for (const std::string& e : s.events)
    if (e.find(text) != std::string::npos) return true;
  return false;
}

// The paper's scene 1 over its first 20 frames: the red box moves at frame 15 and must get its
// own map at once; the static map never loses track.
TEST(EndToEndScene1, MoverGetsItsOwnMapWithinTwoFrames) {
  test::TempDir tmp;
  Render("paper_scene1_desk_discrete", 20, tmp / "seq");
  const RunSummary s = RunOn(tmp / "seq", tmp / "run");
  EXPECT_EQ(s.ok, 20);
  EXPECT_EQ(s.maps, 2);
  const Json m = Eval(tmp / "run", tmp / "seq");
  ASSERT_EQ(m["objects"].size(), 1u);
  const Json& obj = m["objects"][0];
  ASSERT_FALSE(obj["map_id"].is_null());
  EXPECT_LE(obj["detection_latency_frames"].get<int>(), 2);
  EXPECT_GE(obj["detection_latency_frames"].get<int>(), 0);
  EXPECT_LT(m["camera"]["ate_rmse_m"].get<double>(), 0.015);
  EXPECT_LT(obj["ate_rmse_m"].get<double>(), 0.02);
  EXPECT_GT(obj["f1"].get<double>(), 0.6);
  // The box stood in the static map from frame 0 until it moved: objects_history/ holds its
  // poses before the detection, scored apart, close to the truth.
  EXPECT_TRUE(fs::exists(tmp / "run" / "objects_history" /
                         (std::to_string(obj["map_id"].get<int>()) + ".txt")));
  ASSERT_TRUE(obj.contains("coverage_with_history"));
  EXPECT_GT(obj["coverage_with_history"].get<double>(), obj["coverage"].get<double>());
  EXPECT_EQ(obj["frames_with_history"].get<int>(), 20);
  EXPECT_LT(obj["ate_rmse_with_history_m"].get<double>(), 0.02);
  EXPECT_LT(obj["rot_rmse_with_history_deg"].get<double>(), 2.0);
  // The box's top face was a static plane landmark from frame 0; it stays a static inlier after
  // the box slid (the same plane), and it is the only static measurement of it, so it leaves the
  // static map with the box (detection.move_static_landmarks).
  EXPECT_EQ(StaticLandmarksOn(tmp / "run", tmp / "seq", 1, "plane"), 0);
}

// With the fast preset the box's map is lost in frames 35-37 (the box moved at frame 35) and the
// static keyframe of frame 35 makes static landmarks of the box. When the map relocalises at
// frame 38 it takes back those its measurements matched (detection.reclaim_on_relocalisation);
// without that they stay static, and the box's top plane among them would keep the box's faces
// out of later plane hypotheses (a static inlier is no candidate).
TEST(EndToEndScene1, ARelocalisedObjectTakesBackWhatTheStaticMapTookWhileItWasLost) {
  test::TempDir tmp;
  Render("paper_scene1_desk_discrete", 40, tmp / "seq");
  // Verifying plane hypotheses against every view's descriptors finds the box at frame 36 in
  // this run (plane hypotheses), and with plane pairs it is not relocalised at 38 either, so the
  // loss the test needs comes from triplets alone, verified by the creating descriptors and the
  // inlier bars only (the photometric check off).
  std::vector<std::string> fast = FastPresetSets();
  fast.push_back("registration.plane_verification_views=false");
  fast.push_back("registration.plane_pair_hypotheses=false");
  fast.push_back(kInlierBarsOnly);
  std::vector<std::string> keep = fast;
  keep.push_back("detection.reclaim_on_relocalisation=false");
  const RunSummary with = RunOn(tmp / "seq", tmp / "reclaim", fast);
  const RunSummary without = RunOn(tmp / "seq", tmp / "keep", keep);
  ASSERT_TRUE(HasEvent(with, "object map 1 relocalised at frame 38"))
      << "the run no longer loses the box at frame 35: the test needs another loss";
  EXPECT_TRUE(HasEvent(with, "reclaimed"));
  EXPECT_FALSE(HasEvent(without, "reclaimed"));
  const int on_box_with = StaticLandmarksOn(tmp / "reclaim", tmp / "seq", 1, "", 35, 37);
  const int on_box_without = StaticLandmarksOn(tmp / "keep", tmp / "seq", 1, "", 35, 37);
  // Measured: 21 of 41 stay (those frame 38 did not match, in keyframe segments less than half
  // reclaimed).
  EXPECT_GT(on_box_without, 10);
  EXPECT_LT(on_box_with, on_box_without * 2 / 3) << on_box_with << " of " << on_box_without;
  const Json a = Eval(tmp / "reclaim", tmp / "seq"), b = Eval(tmp / "keep", tmp / "seq");
  EXPECT_LT(a["maps"][0]["contamination"].get<double>(),
            b["maps"][0]["contamination"].get<double>());
}

// The per-frame pose errors of ground-truth object `gt_id` in RUN/metrics.objects.csv
// (gt_id,map_id,frame,trans_err_m,rot_err_deg,...): frame -> (translation error m, rotation
// error deg).
std::map<int, std::pair<double, double>> ObjectErrors(const fs::path& run, int gt_id) {
  std::map<int, std::pair<double, double>> out;
  for (const auto& cells : CsvRows(run / "metrics.objects.csv")) {
    if (cells.size() >= 5 && std::stoi(cells[0]) == gt_id) {
      out[std::stoi(cells[2])] = {std::stod(cells[3]), std::stod(cells[4])};
    }
  }
  return out;
}

// The entry of metrics.json's "objects" named `name`; a failure, and an entry with null map_id and
// f1, if there is none.
const Json& ObjectNamed(const Json& metrics, const std::string& name) {
  static const Json none = Json::object({{"map_id", nullptr}, {"f1", nullptr}});
  for (const Json& o : metrics["objects"]) {
    if (o["name"] == name) return o;
  }
  ADD_FAILURE() << "no " << name << " in " << metrics.dump();
  return none;
}

// The fast preset at run seed 0 on `seq`, into tmp/default, and with `change` added, into
// tmp/changed: an option's effect on one render.
std::pair<RunSummary, RunSummary> FastDefaultAndChanged(const fs::path& seq, const fs::path& tmp,
                                                        const std::string& change) {
  std::vector<std::string> changed = FastPresetSets();
  changed.push_back(change);
  RunSummary fast = RunOn(seq, tmp / "default", FastPresetSets(), 0);
  return {std::move(fast), RunOn(seq, tmp / "changed", changed, 0)};
}

// Column `column` (0-based) of FILE's first row whose first column is `frame` and, with
// map >= 0, whose second is `map` (metrics.classification.csv, map_stats.csv).
double CsvValue(const fs::path& file, int frame, int map, int column) {
  for (const auto& cells : CsvRows(file)) {
    if (cells.size() > static_cast<size_t>(column) && std::stoi(cells[0]) == frame &&
        (map < 0 || std::stoi(cells[1]) == map)) {
      return std::stod(cells[static_cast<size_t>(column)]);
    }
  }
  ADD_FAILURE() << file << " has no row for frame " << frame << " map " << map;
  return 0.0;
}

// paper_scene1_desk_discrete's first 50 frames, rendered once, run once with the default config
// (BA sync, RunOn's seed 5). The box turns in place at frame 25 (by 40 deg) and at frame 45 (by 50
// deg, while the camera jumps); at 45 SIFT finds no correct match between the new view and the
// box's map.
class EndToEndScene1Turns : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    Render("paper_scene1_desk_discrete", 50, tmp_->path() / "seq");
    summary_ = new RunSummary(RunOn(tmp_->path() / "seq", tmp_->path() / "default"));
    Eval(tmp_->path() / "default", tmp_->path() / "seq");
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete tmp_;
    summary_ = nullptr;
    tmp_ = nullptr;
  }
  static fs::path Dir() { return tmp_->path(); }
  // The first frame in [45, 49] in which the box has a pose, or -1.
  static int FirstFoundAfterTheTurn(const std::map<int, std::pair<double, double>>& errors) {
    for (int frame = 45; frame <= 49; ++frame)
      if (errors.count(frame)) return frame;
    return -1;
  }
  // The box's pose error is below 1 cm and 2 deg in every frame from `from` to 49.
  static void ExpectBoxRightFrom(const std::map<int, std::pair<double, double>>& errors, int from) {
    for (int frame = from; frame <= 49; ++frame) {
      ASSERT_TRUE(errors.count(frame)) << "frame " << frame << " not localised";
      EXPECT_LT(errors.at(frame).first, 0.01) << frame;
      EXPECT_LT(errors.at(frame).second, 2.0) << frame;
    }
  }
  static test::TempDir* tmp_;
  static RunSummary* summary_;
};
test::TempDir* EndToEndScene1Turns::tmp_ = nullptr;
RunSummary* EndToEndScene1Turns::summary_ = nullptr;

// Pose hypotheses from triplets of the box's faces (registration.plane_relocalisation), verified
// by matching by projection, find the box within two frames of its 50 deg turn (this run, seed 5:
// at 45); without them it stays lost. Measured on the acceptance render's first 50 frames, run
// seeds 0-7, before the all-views verification (registration.plane_verification_views): found at
// frame 45 on seeds 1-7 and at 47 on seed 0 (at 45 its best hypothesis verified with 7 inliers,
// one short of min_object_inliers), pose errors 5-6 mm and 0.3-0.7 deg from then on. (Those
// numbers are by the inlier bars alone; this test's runs use the default, the photometric check
// on: it acts only inside the plane hypotheses, which the run "none" turns off.)
TEST_F(EndToEndScene1Turns, PlaneHypothesesFindTheBoxWithinTwoFramesOfItsFiftyDegreeTurn) {
  RunOn(Dir() / "seq", Dir() / "none", {"registration.plane_relocalisation=false"});
  Eval(Dir() / "none", Dir() / "seq");
  EXPECT_EQ(summary_->maps, 2);
  EXPECT_TRUE(HasEvent(*summary_, "(plane hypotheses)"));
  const auto a = ObjectErrors(Dir() / "default", 1), b = ObjectErrors(Dir() / "none", 1);
  const int found = FirstFoundAfterTheTurn(a);
  ASSERT_GE(found, 45) << "the box was not found in frames 45-49";
  EXPECT_LE(found, 47);
  ExpectBoxRightFrom(a, found);
  EXPECT_EQ(FirstFoundAfterTheTurn(b), -1) << "the box was found without plane hypotheses";
}

// Once the box stands still after the turn, the static keyframe of frame 45 has made static
// plane landmarks of its faces, and those faces are static inliers from frame 46 on. The
// hypotheses also use such planes when their landmark is newer than the box map's last tracked
// frame (registration.plane_hypotheses_on_recent_static); without that the box is tried only in
// frame 45. On run seed 0 (the acceptance runs' seed), verifying against the creating
// descriptors only (registration.plane_verification_views off) and by the inlier bars alone
// (registration.photometric_verification off), the best hypothesis at 45
// verifies with one inlier too few, and the box is found at 47 with the rule and not at all
// without it. (With every view's descriptor it verifies at 45 with 9.)
TEST_F(EndToEndScene1Turns, PlaneHypothesesAlsoUseTheFacesTheStaticMapTookWhileTheBoxWasLost) {
  const RunSummary with =
      RunOn(Dir() / "seq", Dir() / "seed0",
            {"registration.plane_verification_views=false", kInlierBarsOnly}, 0);
  RunOn(Dir() / "seq", Dir() / "old_static",
        {"registration.plane_verification_views=false", kInlierBarsOnly,
         "registration.plane_hypotheses_on_recent_static=false"},
        0);
  EXPECT_TRUE(HasEvent(with, "(plane hypotheses)"));
  Eval(Dir() / "seed0", Dir() / "seq");
  Eval(Dir() / "old_static", Dir() / "seq");
  const auto a = ObjectErrors(Dir() / "seed0", 1), b = ObjectErrors(Dir() / "old_static", 1);
  const int found = FirstFoundAfterTheTurn(a);
  ASSERT_GT(found, 45) << "found in the turn's own frame: the test needs a later relocalisation";
  ExpectBoxRightFrom(a, found);
  EXPECT_EQ(FirstFoundAfterTheTurn(b), -1);
}

// The verification compares every keyframe's descriptor of a landmark
// (registration.plane_verification_views): on run seed 0, by the inlier bars alone
// (registration.photometric_verification off), the right hypothesis at frame 45 then
// verifies with 9 inliers (7 with the creating descriptors only, one short), so the box is found
// in the turn's own frame instead of at 47.
TEST_F(EndToEndScene1Turns, EveryViewOfALandmarkVerifiesTheBoxInTheTurnsOwnFrame) {
  RunOn(Dir() / "seq", Dir() / "views", {kInlierBarsOnly}, 0);
  RunOn(Dir() / "seq", Dir() / "creating",
        {"registration.plane_verification_views=false", kInlierBarsOnly}, 0);
  Eval(Dir() / "views", Dir() / "seq");
  Eval(Dir() / "creating", Dir() / "seq");
  const auto a = ObjectErrors(Dir() / "views", 1), b = ObjectErrors(Dir() / "creating", 1);
  EXPECT_EQ(FirstFoundAfterTheTurn(a), 45);
  ExpectBoxRightFrom(a, 45);
  EXPECT_GT(FirstFoundAfterTheTurn(b), 45);
}

// With the fast preset (SIFT without its upsampled octave) the box's map holds three plane
// landmarks at the 50 deg turn, and the turn hides one of those faces and shows one the map never
// saw: no frame triple matches three of its planes. A pair of faces it knows fixes the rotation and
// the pose up to a slide along their edge, and one point match fixes that
// (registration.plane_pair_hypotheses). With them the box is found after the turn and right from
// then on; without them it stays lost in frames 45-49 (both by the inlier bars alone:
// registration.photometric_verification off).
TEST_F(EndToEndScene1Turns, PlanePairsFindTheBoxAfterTheTurnWithTheFastPreset) {
  const std::vector<std::string> fast = FastPresetSets();
  std::vector<std::string> pairs = fast, triplets = fast;
  for (auto* sets : {&pairs, &triplets}) sets->push_back(kInlierBarsOnly);
  pairs.push_back("registration.plane_pair_hypotheses=true");
  triplets.push_back("registration.plane_pair_hypotheses=false");
  RunOn(Dir() / "seq", Dir() / "fast_pairs", pairs);
  RunOn(Dir() / "seq", Dir() / "fast_triplets", triplets);
  Eval(Dir() / "fast_pairs", Dir() / "seq");
  Eval(Dir() / "fast_triplets", Dir() / "seq");
  const auto a = ObjectErrors(Dir() / "fast_pairs", 1),
             b = ObjectErrors(Dir() / "fast_triplets", 1);
  const int found = FirstFoundAfterTheTurn(a);
  ASSERT_GE(found, 45) << "the box was not found in frames 45-49 with plane pairs";
  ExpectBoxRightFrom(a, found);
  EXPECT_EQ(FirstFoundAfterTheTurn(b), -1) << "the box was found without plane pairs";
}

// On scene 1 rendered with noise and texture seed 7 the right pose after the box's 50 deg turn is
// among the plane hypotheses but verifies with 6-7 SIFT inliers at an inlier ratio of 0.29-0.39
// (min_object_inliers is 8, the ratio bar 0.4), and so do the box's symmetric wrong poses: by the
// inlier bars alone the box is lost for good. The photometric check (on by default;
// registration.photometric_verification) carries the pixels of the box's faces, by each pose,
// into the keyframe that sees most of them: the right pose lines the textures up (NCC 0.8 and
// more), the wrong ones carry them onto other faces (below 0.4). With it the box is found in the
// turn's own frame and right from then on.
TEST_F(EndToEndScene1Turns, PhotometricVerificationFindsTheBoxAfterTheTurnOnAnotherRender) {
  test::TempDir tmp;
  Render("paper_scene1_desk_discrete", 50, tmp / "seq", 7);
  RunOn(tmp / "seq", tmp / "photometric", {}, 0);  // the default
  RunOn(tmp / "seq", tmp / "bars", {kInlierBarsOnly}, 0);
  Eval(tmp / "photometric", tmp / "seq");
  Eval(tmp / "bars", tmp / "seq");
  const auto a = ObjectErrors(tmp / "photometric", 1), b = ObjectErrors(tmp / "bars", 1);
  EXPECT_EQ(FirstFoundAfterTheTurn(a), 45);
  ExpectBoxRightFrom(a, 45);
  EXPECT_EQ(FirstFoundAfterTheTurn(b), -1) << "found without the photometric check: the case "
                                              "this test is about no longer arises";
}

// At frame 25 the box turns a face into view that its map has no landmark of: 6 of that plane
// segment's 31 points are inliers of the box, and its plane is one. The whole segment goes to the
// box (detection.whole_claimed_planes). Without that the rest goes to the static map, whose
// keyframe at frame 25 makes static landmarks of it, and those keep the face static in the frames
// after. Measured: box F1 of frames 25-29 1.0 with the rule, 0.74-0.94 without; static landmarks
// made on the box in those frames 0 and 24.
TEST_F(EndToEndScene1Turns, AFaceWhosePlaneTheBoxClaimedGoesToTheBoxWhole) {
  RunOn(Dir() / "seq", Dir() / "points_only", {"detection.whole_claimed_planes=false"});
  Eval(Dir() / "points_only", Dir() / "seq");
  double with = 0, without = 0;
  for (int frame = 25; frame <= 29; ++frame) {
    with += CsvValue(Dir() / "default" / "metrics.classification.csv", frame, -1, 3) / 5;
    without += CsvValue(Dir() / "points_only" / "metrics.classification.csv", frame, -1, 3) / 5;
  }
  EXPECT_GT(with, 0.97);
  EXPECT_GT(with, without + 0.1);
  const int on_box_with = StaticLandmarksOn(Dir() / "default", Dir() / "seq", 1, "", 25, 29);
  const int on_box_without = StaticLandmarksOn(Dir() / "points_only", Dir() / "seq", 1, "", 25, 29);
  EXPECT_GT(on_box_without, 10);
  EXPECT_LT(on_box_with, on_box_without / 4) << on_box_with << " of " << on_box_without;
}

// On run seed 1, by the inlier bars alone (registration.photometric_verification off), without
// the whole-plane rule (whose new landmarks at frame 25 change what
// verifies at 45) and verifying against the creating descriptors only
// (registration.plane_verification_views off), two hypotheses verify at the 50 deg turn with 8
// inliers each: the right pose and one turned by 120 deg (a box's faces are symmetric as planes).
// The one whose point inliers match best (lowest median descriptor distance;
// registration.plane_hypothesis_min_lead) is the right one; the most-inliers rule alone keeps the
// first, and the box's map goes on at the wrong pose. (With the whole-plane rule, seeds 0-7 gave
// the same poses under either rule; so does seed 1 with the all-views verification alone.)
TEST_F(EndToEndScene1Turns, DescriptorDistanceDecidesBetweenSymmetricPlaneHypotheses) {
  const std::vector<std::string> old = {"detection.whole_claimed_planes=false",
                                        "registration.plane_verification_views=false",
                                        kInlierBarsOnly};
  std::vector<std::string> most = old;
  most.push_back("registration.plane_hypothesis_min_lead=0");
  RunOn(Dir() / "seq", Dir() / "lead", old, 1);
  RunOn(Dir() / "seq", Dir() / "most", most, 1);
  Eval(Dir() / "lead", Dir() / "seq");
  Eval(Dir() / "most", Dir() / "seq");
  const auto a = ObjectErrors(Dir() / "lead", 1), b = ObjectErrors(Dir() / "most", 1);
  ExpectBoxRightFrom(a, 45);
  ASSERT_TRUE(b.count(46));
  EXPECT_GT(b.at(46).second, 30.0) << "the most-inliers rule picked the right pose here";
}

// two_objects_simultaneous, rendered once, run once with the default config (BA sync, seed 5);
// each test compares that run with one that turns a classification rule off.
class EndToEndTwoObjects : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    Render("two_objects_simultaneous", 90, tmp_->path() / "seq");
    RunOn(tmp_->path() / "seq", tmp_->path() / "default");
    Eval(tmp_->path() / "default", tmp_->path() / "seq");
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static fs::path Dir() { return tmp_->path(); }
  static double MeanF1(const char* run, int first, int last) {
    double sum = 0;
    for (int frame = first; frame <= last; ++frame)
      sum += CsvValue(Dir() / run / "metrics.classification.csv", frame, -1, 3);
    return sum / (last - first + 1);
  }
  static test::TempDir* tmp_;
};
test::TempDir* EndToEndTwoObjects::tmp_ = nullptr;

// The frame each map first appears in RUN/map_stats.csv (frame,map,...).
std::map<int, int> MapCreationFrames(const fs::path& run) {
  std::map<int, int> first;
  for (const auto& cells : CsvRows(run / "map_stats.csv")) {
    if (cells.size() < 2) continue;
    const int frame = std::stoi(cells[0]), map = std::stoi(cells[1]);
    if (!first.count(map)) first[map] = frame;
  }
  return first;
}

// Both movers start with small shifts, and their old places still show surface, so with
// detection.weak_candidate_outliers above any candidate's outlier count every group is weak: it
// must wait for the same landmarks to move in the next frame, where they still do. Each map then
// starts exactly one frame later (measured: frames 22 and 23 instead of 21 and 22, run seed 5),
// which exercises the second-frame path that the default (5) leaves to small noisy candidates.
TEST_F(EndToEndTwoObjects, AWeakGroupStartsItsMapWhenItMovesAgainInTheNextFrame) {
  RunOn(Dir() / "seq", Dir() / "weak", {"detection.weak_candidate_outliers=1000"});
  const std::map<int, int> by_default = MapCreationFrames(Dir() / "default");
  const std::map<int, int> waited = MapCreationFrames(Dir() / "weak");
  ASSERT_EQ(by_default.size(), 3u) << "the static map and two object maps";
  ASSERT_EQ(waited.size(), 3u);
  for (int k : {1, 2}) {
    ASSERT_TRUE(by_default.count(k) && waited.count(k)) << "map " << k;
    EXPECT_EQ(waited.at(k), by_default.at(k) + 1) << "map " << k;
  }
}

// From frame 50 on the can passes 5-10 mm behind the static can (the scene is lint-clean: the
// two never interpenetrate). Seen from the camera the depth step where the can's silhouette
// meets the static can is within the discontinuity threshold, so one depth segment spans both
// cans and holds static inliers, which block the whole-segment rule, and a matched segment gives
// all of it to the can. Deciding such mixed segments point by point against the can's inliers
// (detection.min_mixed_claims) keeps the can's points right. Measured on run seeds 0, 1, 2, 5
// (docs/pipeline.md): object F1 of frames 62-89 0.993-0.995 with the rule, 0.498-0.505
// without; the can's F1 0.988-0.991 against 0.635-0.646.
TEST_F(EndToEndTwoObjects, MixedSegmentsKeepTheCanApartFromTheStaticCan) {
  RunOn(Dir() / "seq", Dir() / "whole", {"detection.min_mixed_claims=0"});
  Eval(Dir() / "whole", Dir() / "seq");
  EXPECT_GT(MeanF1("default", 62, 89), MeanF1("whole", 62, 89) + 0.2);
  EXPECT_GT(MeanF1("default", 62, 89), 0.95);
}

// A segment an object map claimed a quarter of (detection.min_claimed_fraction), or whose plane
// and 3 points it claimed (detection.whole_claimed_planes), that holds no static inlier and lies
// within the object's extent, goes to the object whole: the crate's faces its registration did
// not reach. Measured before the plane rule existed, run seeds 0, 1, 2, 5: crate F1 0.997-0.998
// with the fraction rule, 0.939-0.965 without; its map's contamination 0.0% either way. On this
// run (seed 5) the crate is 0.998 with both rules, 0.986 with the plane rule alone, 0.942 with
// neither.
TEST_F(EndToEndTwoObjects, WholeSegmentClaimRaisesTheCrateF1WithoutAddingContamination) {
  RunOn(Dir() / "seq", Dir() / "inliers",
        {"detection.min_claimed_fraction=2", "detection.whole_claimed_planes=false"});
  RunOn(Dir() / "seq", Dir() / "planes_only", {"detection.min_claimed_fraction=2"});
  const Json a = LoadJsonFile(Dir() / "default" / "metrics.json");
  const Json b = Eval(Dir() / "inliers", Dir() / "seq");
  const Json c = Eval(Dir() / "planes_only", Dir() / "seq");
  auto crate = [](const Json& m) -> const Json& { return ObjectNamed(m, "crate"); };
  auto contamination = [](const Json& m, int map_id) {
    for (const Json& map : m["maps"]) {
      if (map["map_id"].get<int>() == map_id && !map["contamination"].is_null())
        return map["contamination"].get<double>();
    }
    ADD_FAILURE() << "no contamination for map " << map_id;
    return 1.0;
  };
  const Json& ca = crate(a);
  const Json& cb = crate(b);
  ASSERT_FALSE(ca["map_id"].is_null());
  ASSERT_FALSE(cb["map_id"].is_null());
  EXPECT_GT(ca["f1"].get<double>(), cb["f1"].get<double>() + 0.03);
  // The fraction rule still adds to the plane rule (the crate's segments without a plane).
  EXPECT_GT(ca["f1"].get<double>(), crate(c)["f1"].get<double>() + 0.005);
  EXPECT_LE(contamination(a, ca["map_id"].get<int>()),
            contamination(b, cb["map_id"].get<int>()) + 0.005);
  EXPECT_LE(contamination(a, ca["map_id"].get<int>()), 0.02);  // measured 0.0%
}

// Scene 1 rendered with noise and texture seed 11: the box jumps 11 cm at frame 15, while the
// camera jumps to a new view, and only 3 of its 21 points match static landmarks, 3 outliers
// that share no motion: no detection. Without detection.hold_back_frames the box's other 18
// points became static landmarks at its new place in that frame, so at frame 16 it looked static
// and the box was found only after its next jump (latency 20 in the 60-frame run). Held back,
// its points keep matching their old landmarks and it gets its own map at frame 17.
TEST(EndToEndScene1Render11, ASegmentThatLooksMovingAddsNothingToTheStaticMap) {
  test::TempDir tmp;
  Render("paper_scene1_desk_discrete", 25, tmp / "seq", 11);
  const RunSummary with = RunOn(tmp / "seq", tmp / "with");
  const RunSummary without = RunOn(tmp / "seq", tmp / "without", {"detection.hold_back_frames=0"});
  EXPECT_EQ(with.ok, 25);
  const Json a = Eval(tmp / "with", tmp / "seq"), b = Eval(tmp / "without", tmp / "seq");
  const Json& box = ObjectNamed(a, "red_box");
  ASSERT_FALSE(box["map_id"].is_null());
  EXPECT_GE(box["detection_latency_frames"].get<int>(), 0);
  EXPECT_LE(box["detection_latency_frames"].get<int>(), 2);
  EXPECT_TRUE(HasEvent(with, "object map 1 created at frame 17"));
  const Json& late = ObjectNamed(b, "red_box");
  EXPECT_TRUE(late["map_id"].is_null() || late["detection_latency_frames"].get<int>() > 2)
      << "the box no longer goes unseen at frame 15 on this render without the rule";
}

// The same render with the fast preset: at frame 15 the box's 4 matched points are outliers
// that share its 13 cm motion, but 3 of their 4 old places still show a surface at the old
// depth (the box slid along its own face), which the repeated-texture test took for a texture
// period and rejected; the static map then took the box's new place. None of those 3 places
// shows a twin of its landmark (detection.texture_twins), so the box is a candidate, waits one
// frame as a weak group and gets its map at frame 16 (measured without twins: at frame 35).
TEST(EndToEndScene1Render11, AnObjectThatSlidAlongItsFaceIsNoRepeatedTexture) {
  test::TempDir tmp;
  Render("paper_scene1_desk_discrete", 20, tmp / "seq", 11);
  const auto [with, b] =
      FastDefaultAndChanged(tmp / "seq", tmp.path(), "detection.texture_twins=false");
  EXPECT_TRUE(HasEvent(with, "object map 1 created at frame 16"));
  const Json a = Eval(tmp / "default", tmp / "seq");
  const Json& box = ObjectNamed(a, "red_box");
  ASSERT_FALSE(box["map_id"].is_null());
  EXPECT_LE(box["detection_latency_frames"].get<int>(), 2);
  EXPECT_EQ(b.maps, 1) << "the box is no longer rejected as repeated texture without twins";
}

// On this render the box jumps (11 cm, 30 deg) at frame 15 and its map starts at frame 17, from 3
// outliers that share its motion. Its poses before the detection (objects_history/) end at frame
// 14, the last in which one of those outliers was a static inlier: in frames 15 and 16 it had
// moved and was not found yet. Where it stood rested on those 3 outliers; at the end of the run
// it is refitted to the static landmarks at its old place (detection.refit_history).
TEST(EndToEndScene1Render11, WhereTheBoxStoodIsRefittedToTheLandmarksAtItsOldPlace) {
  test::TempDir tmp;
  Render("paper_scene1_desk_discrete", 25, tmp / "seq", 11);
  const RunSummary with = RunOn(tmp / "seq", tmp / "with");
  RunOn(tmp / "seq", tmp / "without", {"detection.refit_history=false"});
  EXPECT_TRUE(HasEvent(with, "object map 1 created at frame 17"));
  const auto history = ReadTumTrajectory(tmp / "with" / "objects_history" / "1.txt");
  EXPECT_EQ(history.size(), 15u) << "frames 0-14";
  const Json a = Eval(tmp / "with", tmp / "seq"), b = Eval(tmp / "without", tmp / "seq");
  const Json& box = ObjectNamed(a, "red_box");
  const Json& old = ObjectNamed(b, "red_box");
  ASSERT_TRUE(box.contains("rot_rmse_with_history_deg"));
  ASSERT_TRUE(old.contains("rot_rmse_with_history_deg"));
  EXPECT_EQ(box["frames_with_history"].get<int>(), 23);
  EXPECT_LT(box["ate_rmse_with_history_m"].get<double>(), 0.005);
  EXPECT_LT(box["rot_rmse_with_history_deg"].get<double>(), 1.0);
  EXPECT_GT(old["rot_rmse_with_history_deg"].get<double>(),
            box["rot_rmse_with_history_deg"].get<double>() + 1.0)
      << "the detection's motion is no longer 1 deg worse than the refit on this render";
  // Only objects_history/ changes: the online poses are the same.
  EXPECT_EQ(test::ReadFile(tmp / "with" / "objects" / "1.txt"),
            test::ReadFile(tmp / "without" / "objects" / "1.txt"));
}

// two_objects_simultaneous rendered with noise and texture seed 12, fast preset, run seed 0 (the
// acceptance runs' seed): the can turns and shows its map few SIFT points it knows; its
// frame-based poses fall to 5-7 inliers, below min_object_inliers, and a cylinder gives no plane
// hypotheses. With registration.photometric_frame_poses the photometric check passes those poses
// (they line the can's texture up with its keyframes), and one map tracks the can to the end;
// without, the map is lost and the can starts new maps. Measured: can F1 0.989 with 3 maps in the
// run, 0.695 with 7.
TEST(EndToEndTwoObjectsRender12, PhotometricallyVerifiedFramePosesKeepTheTurningCanInOneMap) {
  test::TempDir tmp;
  Render("two_objects_simultaneous", 90, tmp / "seq", 12);
  const auto [with, without] =
      FastDefaultAndChanged(tmp / "seq", tmp.path(), "registration.photometric_frame_poses=false");
  const Json a = Eval(tmp / "default", tmp / "seq"), b = Eval(tmp / "changed", tmp / "seq");
  auto can = [](const Json& m) -> const Json& { return ObjectNamed(m, "can"); };
  ASSERT_FALSE(can(a)["map_id"].is_null());
  ASSERT_FALSE(can(b)["map_id"].is_null());
  EXPECT_GT(can(a)["f1"].get<double>(), 0.95);
  EXPECT_GT(can(a)["f1"].get<double>(), can(b)["f1"].get<double>() + 0.2);
  EXPECT_EQ(with.maps, 3) << "the static map, the crate's and the can's";
  EXPECT_GT(without.maps, with.maps);
}

// object_dominant_view: a big box fills much of the view and starts to move at frame 15; at
// frame 20 a part of it that its map's registration had not reached is detected as moving. That
// part moves exactly as the tracked box does (since the place the box stood before it moved), so
// it joins map 1 (detection.join_tracked_by_motion) instead of starting a second object map.
TEST(EndToEndObjectDominant, PartsMovingLikeATrackedObjectJoinItsMap) {
  test::TempDir tmp;
  Render("object_dominant_view", 24, tmp / "seq");
  const RunSummary joined = RunOn(tmp / "seq", tmp / "joined");
  const RunSummary apart =
      RunOn(tmp / "seq", tmp / "apart", {"detection.join_tracked_by_motion=false"});
  EXPECT_EQ(joined.maps, 2);
  EXPECT_EQ(apart.maps, 3);
  const Json a = Eval(tmp / "joined", tmp / "seq");
  const Json b = Eval(tmp / "apart", tmp / "seq");
  ASSERT_EQ(a["objects"].size(), 1u);
  ASSERT_FALSE(a["objects"][0]["map_id"].is_null());
  EXPECT_GT(a["objects"][0]["f1"].get<double>(), b["objects"][0]["f1"].get<double>());
}

// static_only rendered with noise and texture seed 7, fast preset, run seed 0: at frame 35 a
// 9-point segment near the image's left edge has 3 matched static landmarks, all 3 outliers
// sharing a 2 cm "motion", and all 3 old places still show their surface: one frame of
// noise, not a mover. Without detection.weak_candidate_outliers it starts an object map that
// never registers again; with it, such a weak candidate waits for the same landmarks to move in
// the next frame, which they do not.
TEST(EndToEndStaticOnly, AWeakCandidateWithoutVacatedPlacesWaitsForASecondFrame) {
  test::TempDir tmp;
  Render("static_only", 40, tmp / "seq", 7);
  const auto [a, b] =
      FastDefaultAndChanged(tmp / "seq", tmp.path(), "detection.weak_candidate_outliers=0");
  EXPECT_EQ(a.ok, 40);
  EXPECT_EQ(a.maps, 1) << "no object map on a static scene";
  EXPECT_EQ(b.maps, 2) << "the case this guards against no longer arises on this render";
}

// static_only (its own render), fast preset, run seed 0: a 9-point segment has 3 matched static
// landmarks, all 3 outliers that share no motion, at frame 44, so detection.hold_back_frames
// keeps it out of the static map; at frame 45 its 3 matches are outliers again and share a 3 cm
// "motion", and 2 of their 3 old places show another depth. A 3 cm shift is within the
// tolerance a vacated place is judged by (the surface moved by so little still covers its old
// place), so those places are no evidence: the weak group waits for a second frame and no map
// starts. Vacancy counted below 5 cm (vacated_check_min_shift_m 0.02) starts one.
TEST(EndToEndStaticOnly, OldPlacesLeftBySmallShiftsAreNoEvidenceOfMotion) {
  test::TempDir tmp;
  Render("static_only", 50, tmp / "seq");
  const auto [a, b] =
      FastDefaultAndChanged(tmp / "seq", tmp.path(), "detection.vacated_check_min_shift_m=0.02");
  EXPECT_EQ(a.ok, 50);
  EXPECT_EQ(a.maps, 1) << "no object map on a static scene";
  EXPECT_TRUE(HasEvent(b, "object map 1 created at frame 45"))
      << "the case this guards against no longer arises on this render";
}

// static_only rendered with seed 12, fast preset, run seed 0: an 11-point segment has 4 matched
// static landmarks, all outliers sharing no motion, in frames 27 and 28. Held back from the
// static map in both frames (detection.hold_back_frames above 1), it kept those outliers until
// at frame 29 five of them agreed on an 8.8 mm "motion", enough for a map. Held back for one
// frame only (the default), its points become static landmarks at frame 28 and no map starts.
TEST(EndToEndStaticOnlyRender12, ASegmentIsHeldBackFromTheStaticMapForOneFrameOnly) {
  test::TempDir tmp;
  Render("static_only", 32, tmp / "seq", 12);
  const auto [s, unlimited] =
      FastDefaultAndChanged(tmp / "seq", tmp.path(), "detection.hold_back_frames=100");
  EXPECT_EQ(s.ok, 32);
  EXPECT_EQ(s.maps, 1) << "no object map on a static scene";
  EXPECT_TRUE(HasEvent(unlimited, "object map 1 created at frame 29"))
      << "the case this guards against no longer arises on this render";
}

}  // namespace
}  // namespace jr
