#include "eval/evaluate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/tum.h"
#include "support/run_from_gt.h"
#include "support/test_util.h"

namespace jr::eval {
namespace {
namespace fs = std::filesystem;

struct Fixture {
  test::TempDir tmp;
  fs::path seq_dir = tmp / "seq";
  fs::path run_dir = tmp / "run";
  explicit Fixture(const test::TestSequenceOptions& so = {}, const test::RunFromGtOptions& ro = {},
                   bool write_run = true) {
    test::MakeTestSequence(seq_dir, so);
    if (write_run) test::WriteRunFromGroundTruth(seq_dir, run_dir, ro);
  }
  EvalResult Eval(const EvalOptions& opt = {}) const {
    const Sequence seq = Sequence::Open(seq_dir);
    const GroundTruth gt = LoadGroundTruth(seq);
    return Evaluate(LoadRunFolder(run_dir), seq, gt, opt);
  }
};

double Num(const Json& j) { return j.get<double>(); }

TEST(Evaluate, RunWrittenFromGroundTruthScoresPerfectly) {
  Fixture fx;
  const EvalResult r = fx.Eval();
  const Json& m = r.metrics;
  ASSERT_TRUE(r.scorable);
  const Json& c = m["camera"];
  EXPECT_LT(Num(c["ate_rmse_m"]), 1e-6);
  EXPECT_LT(Num(c["ate_max_m"]), 1e-6);
  EXPECT_LT(Num(c["rpe_trans_rmse_m"]), 1e-6);
  EXPECT_LT(Num(c["rpe_rot_rmse_deg"]), 1e-4);
  EXPECT_DOUBLE_EQ(Num(c["coverage"]), 1.0);
  EXPECT_EQ(c["lost_frames"], 0);
  EXPECT_LT(Num(c["keyframes_ate_rmse_m"]), 1e-6);
  EXPECT_EQ(c["alignment"]["mode"], "se3");
  const Json& k = m["classification"];
  EXPECT_DOUBLE_EQ(Num(k["object_f1"]), 1.0);
  EXPECT_DOUBLE_EQ(Num(k["accuracy"]), 1.0);
  EXPECT_DOUBLE_EQ(Num(k["mcc"]), 1.0);
  EXPECT_GT(k["n_points"].get<long long>(), 500);
  EXPECT_GT(k["boundary"]["n_points"].get<long long>(), 0);  // grid points near the square's edges
  ASSERT_EQ(m["objects"].size(), 1u);
  const Json& o = m["objects"][0];
  EXPECT_EQ(o["gt_id"], 1);
  EXPECT_EQ(o["model"], "box");
  EXPECT_EQ(o["map_id"], 1);
  EXPECT_LT(Num(o["ate_rmse_m"]), 1e-6);
  EXPECT_LT(Num(o["rot_rmse_deg"]), 1e-4);
  EXPECT_LT(Num(o["ate_rmse_bestfit_m"]), 1e-6);
  EXPECT_DOUBLE_EQ(Num(o["iou_mean"]), 1.0);
  EXPECT_DOUBLE_EQ(Num(o["f1"]), 1.0);
  EXPECT_EQ(o["onset_frame"], 4);                    // moves 2 cm per frame from frame 4, 1600 px
  EXPECT_EQ(o["detection_latency_frames"], 0);       // the map starts at the onset
  EXPECT_DOUBLE_EQ(Num(o["coverage"]), 8.0 / 12.0);  // visible in 12 frames, localised in 8
  ASSERT_EQ(m["maps"].size(), 2u);
  for (const auto& mp : m["maps"]) {
    EXPECT_EQ(Num(mp["contamination"]), 0.0) << mp.dump();
    EXPECT_DOUBLE_EQ(Num(mp["iou_mean"]), 1.0);
    EXPECT_TRUE(mp["keyframes"].is_number());
  }
  EXPECT_EQ(m["maps"][1]["gt_id"], 1);
  EXPECT_EQ(m["runtime"]["frames"], 12);
  EXPECT_DOUBLE_EQ(Num(m["runtime"]["stages"]["frontend"]["median_ms"]), 10.5);
  EXPECT_TRUE(m["runtime"]["peak_rss_mb"].is_null());
  EXPECT_TRUE(r.side_files.count("camera.csv"));
  EXPECT_TRUE(r.side_files.count("iou.csv"));
}

TEST(Evaluate, ObjectMapFromTheFirstFrameHasNegativeLatencyButStaysPerfect) {
  test::RunFromGtOptions ro;
  ro.object_map_from_onset = false;
  Fixture fx({}, ro);
  const Json m = fx.Eval().metrics;
  const Json& o = m["objects"][0];
  EXPECT_EQ(o["detection_latency_frames"], -4);
  EXPECT_DOUBLE_EQ(Num(o["coverage"]), 1.0);
  EXPECT_DOUBLE_EQ(Num(m["classification"]["object_f1"]), 1.0);
}

TEST(Evaluate, SideFilesAreWrittenNextToMetrics) {
  Fixture fx;
  const EvalResult r = fx.Eval();
  WriteEvalResult(r, fx.tmp / "out" / "m.json");
  const Json j = LoadJsonFile(fx.tmp / "out" / "m.json");
  EXPECT_EQ(j["side_files"]["camera.csv"], "m.camera.csv");
  EXPECT_TRUE(fs::exists(fx.tmp / "out" / "m.camera.csv"));
  EXPECT_TRUE(fs::exists(fx.tmp / "out" / "m.objects.csv"));
  EXPECT_TRUE(fs::exists(fx.tmp / "out" / "m.classification.csv"));
  const std::string table = FormatSummaryTable(j);
  EXPECT_NE(table.find("ATE rmse 0.0000"), std::string::npos) << table;
}

// A confusion matrix from a hand-made labels file (the sequence's square is at x 20+2k..59+2k,
// y 30..69 in frame k >= 4, k = frame - 3).
TEST(Evaluate, HandMadeLabelsGiveTheExpectedConfusionMatrix) {
  Fixture fx({}, {}, false);
  fs::create_directories(fx.run_dir);
  test::WriteFile(fx.run_dir / "labels.csv",
                  "frame,timestamp,kind,u,v,depth_m,segment,map\n"
                  "1,100.033333,point3d,40,50,1,-1,0\n"    // box before its onset, static: right
                  "5,100.166667,point3d,5,5,2,-1,0\n"      // static, right
                  "5,100.166667,point3d,100,100,2,-1,0\n"  // static, right
                  "5,100.166667,point3d,150,10,2,-1,0\n"   // static, right
                  "5,100.166667,point3d,120,20,2,-1,1\n"   // static put in the box map
                  "5,100.166667,point3d,44,50,1,-1,1\n"    // box, right
                  "5,100.166667,point3d,50,60,1,-1,1\n"    // box, right
                  "5,100.166667,point2d,40,40,0,-1,0\n"    // box after onset called static
                  "5,100.166667,point3d,45,45,1,-1,-1\n"   // box not assigned
                  "5,100.166667,point3d,24,50,1,-1,1\n");  // on the box's left edge: boundary
  const Json m = fx.Eval().metrics;
  const Json& k = m["classification"];
  EXPECT_EQ(k["confusion"]["counts"], Json::parse("[[3,1,0,0],[1,3,1,0]]")) << k.dump();
  EXPECT_EQ(k["n_points"], 9);
  EXPECT_EQ(k["boundary"]["n_points"], 1);
  EXPECT_NEAR(Num(k["accuracy"]), 6.0 / 9.0, 1e-12);
  EXPECT_NEAR(Num(k["object_precision"]), 3.0 / 4.0, 1e-12);
  EXPECT_NEAR(Num(k["object_recall"]), 3.0 / 5.0, 1e-12);
  EXPECT_NEAR(Num(k["object_f1"]), 2.0 * 3 / (4 + 5), 1e-12);
  // Labels only: no camera metrics, and the hungarian pairs map 0 with static, map 1 with box.
  EXPECT_TRUE(m["camera"]["ate_rmse_m"].is_null());
  EXPECT_EQ(m["objects"][0]["map_id"], 1);
}

TEST(Evaluate, TrajectoryOnlyRunGetsCameraMetricsAndNullsElsewhere) {
  Fixture fx;
  test::TempDir other;
  fs::copy_file(fx.run_dir / "camera.txt", other / "camera.txt");
  const Sequence seq = Sequence::Open(fx.seq_dir);
  const GroundTruth gt = LoadGroundTruth(seq);
  const EvalResult r = Evaluate(LoadRunFolder(other.path()), seq, gt, {});
  EXPECT_TRUE(r.scorable);
  EXPECT_LT(Num(r.metrics["camera"]["ate_rmse_m"]), 1e-6);
  EXPECT_TRUE(r.metrics["camera"]["lost_frames"].is_null());
  EXPECT_TRUE(r.metrics["classification"]["object_f1"].is_null());
  EXPECT_TRUE(r.metrics["objects"][0]["map_id"].is_null());
  EXPECT_TRUE(r.metrics["objects"][0]["ate_rmse_m"].is_null());
  EXPECT_TRUE(r.metrics["runtime"]["fps"].is_null());
  EXPECT_FALSE(r.warnings.empty());
}

// The paper's footnote: when an object dominates the first frames, map 0 follows it. Swap the
// maps of a perfect run: camera metrics must come from map 1 (inverted) and stay perfect.
TEST(Evaluate, DominantObjectInMapZeroSwapsTheRoles) {
  test::RunFromGtOptions ro;
  ro.object_map_from_onset = false;
  ro.write_label_images = false;
  ro.write_landmarks = false;
  Fixture fx({}, ro);
  const auto camera = ReadTumTrajectory(fx.run_dir / "camera.txt");
  const auto object = ReadTumTrajectory(fx.run_dir / "objects" / "1.txt");
  std::vector<StampedPose> new_camera, new_object;
  for (const auto& p : object)
    new_camera.push_back({p.timestamp, p.pose.Inverse()});  // objectmap_from_camera
  for (const auto& p : camera)
    new_object.push_back({p.timestamp, p.pose.Inverse()});  // camera_from_static
  test::WriteFile(fx.run_dir / "camera.txt", FormatTumTrajectory(new_camera, ""));
  test::WriteFile(fx.run_dir / "objects" / "1.txt", FormatTumTrajectory(new_object, ""));
  fs::remove_all(fx.run_dir / "keyframes");
  std::string labels = test::ReadFile(fx.run_dir / "labels.csv"), swapped;
  std::istringstream in(labels);
  std::string line;
  std::getline(in, line);
  swapped = line + "\n";
  while (std::getline(in, line)) {
    const char last = line.back();
    line.back() = last == '0' ? '1' : (last == '1' ? '0' : last);
    swapped += line + "\n";
  }
  test::WriteFile(fx.run_dir / "labels.csv", swapped);
  const Json m = fx.Eval().metrics;
  EXPECT_EQ(m["camera"]["map_id"], 1);
  EXPECT_LT(Num(m["camera"]["ate_rmse_m"]), 1e-6);
  EXPECT_EQ(m["objects"][0]["map_id"], 0);
  EXPECT_LT(Num(m["objects"][0]["ate_rmse_m"]), 1e-6);
  EXPECT_DOUBLE_EQ(Num(m["classification"]["object_f1"]), 1.0);
}

TEST(Evaluate, TwoInstancesOfOneModelCountAsThatModel) {
  test::TestSequenceOptions so;
  so.second_instance = true;
  Fixture fx(so);
  const Json m = fx.Eval().metrics;
  ASSERT_EQ(m["objects"].size(), 2u);
  EXPECT_EQ(m["objects"][0]["model"], "box");
  EXPECT_EQ(m["objects"][1]["model"], "box");
  EXPECT_EQ(m["objects"][0]["map_id"], 1);
  EXPECT_EQ(m["objects"][1]["map_id"], 1);
  EXPECT_LT(Num(m["objects"][0]["ate_rmse_m"]), 1e-6);
  // Instance 2 never moves: its points are right as static, so classification stays perfect.
  EXPECT_DOUBLE_EQ(Num(m["classification"]["object_f1"]), 1.0);
  EXPECT_EQ(m["classification"]["confusion"]["rows"].size(), 2u);  // static, box
  EXPECT_TRUE(m["objects"][1]["onset_frame"].is_null());
}

TEST(Evaluate, ErrorsAreAddedKnownAmounts) {
  // Object map track offset by 3 cm at the object origin from frame 6 on: fixed-offset error
  // 0 for frames 4-5 and 0.03 for 6 frames: RMSE sqrt(6 * 0.03^2 / 8).
  Fixture fx;
  auto obj = ReadTumTrajectory(fx.run_dir / "objects" / "1.txt");
  for (size_t i = 2; i < obj.size(); ++i) obj[i].pose.translation += Eigen::Vector3d(0, 0.03, 0);
  test::WriteFile(fx.run_dir / "objects" / "1.txt", FormatTumTrajectory(obj, ""));
  const Json m = fx.Eval().metrics;
  EXPECT_NEAR(Num(m["objects"][0]["ate_rmse_m"]), std::sqrt(6 * 0.03 * 0.03 / 8), 1e-6);
  // Best fit: a constant offset (in the map frame) cannot follow a step, but gets closer.
  EXPECT_LT(Num(m["objects"][0]["ate_rmse_bestfit_m"]), Num(m["objects"][0]["ate_rmse_m"]));
}

TEST(Evaluate, ContradictoryInputsAreErrors) {
  Fixture fx;
  const Sequence seq = Sequence::Open(fx.seq_dir);
  const GroundTruth gt = LoadGroundTruth(seq);
  // Checksum mismatch.
  Json cfg = LoadJsonFile(fx.run_dir / "config.json");
  cfg["sequence"]["checksum"] = "0000000000000000";
  test::WriteFile(fx.run_dir / "config.json", DumpJson(cfg));
  try {
    Evaluate(LoadRunFolder(fx.run_dir), seq, gt, {});
    FAIL() << "expected a checksum error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("different sequence"), std::string::npos) << e.what();
  }
  EvalOptions no_sum;
  no_sum.verify_checksum = false;
  EXPECT_TRUE(Evaluate(LoadRunFolder(fx.run_dir), seq, gt, no_sum).scorable);
  // Timestamps that never match.
  test::TempDir other;
  test::WriteFile(other / "camera.txt", "5000.0 0 0 0 0 0 0 1\n5000.1 0 0 0 0 0 0 1\n");
  try {
    Evaluate(LoadRunFolder(other.path()), seq, gt, {});
    FAIL() << "expected a timestamp error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("matches a ground-truth pose"), std::string::npos)
        << e.what();
  }
  // Labels on a frame the sequence does not have.
  test::TempDir third;
  test::WriteFile(third / "labels.csv",
                  "frame,timestamp,kind,u,v,depth_m,segment,map\n99,1,point3d,1,1,1,-1,0\n");
  EXPECT_THROW(Evaluate(LoadRunFolder(third.path()), seq, gt, {}), Error);
  // A label image of the wrong size.
  cv::imwrite((fx.run_dir / "labels" / "000003.png").string(),
              cv::Mat(10, 10, CV_16UC1, cv::Scalar(0)));
  EXPECT_THROW(Evaluate(LoadRunFolder(fx.run_dir), seq, gt, no_sum), Error);
}

TEST(Evaluate, EmptyTrajectoryIsNotScorable) {
  Fixture fx({}, {}, false);
  test::WriteFile(fx.run_dir / "camera.txt", "# nothing\n");
  const EvalResult r = fx.Eval();
  EXPECT_FALSE(r.scorable);
  EXPECT_DOUBLE_EQ(Num(r.metrics["camera"]["coverage"]), 0.0);
  EXPECT_TRUE(r.metrics["camera"]["ate_rmse_m"].is_null());
}

TEST(Evaluate, OptionsAreChecked) {
  EvalOptions o;
  o.max_dt_s = 0;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.min_visible_pixels = 0;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace jr::eval
