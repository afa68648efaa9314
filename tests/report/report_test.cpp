// Run and batch reports on a run written from ground truth (tests/support/run_from_gt.h): every
// image the page references exists, is a valid PNG and is not blank; missing parts are listed.
#include "eval/report/report.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>

#include "geometry/mesh.h"
#include "io/json.h"
#include "io/ply.h"
#include "support/run_from_gt.h"
#include "support/test_util.h"

namespace jr {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> ReferencedImages(const std::string& html) {
  std::vector<std::string> out;
  const std::regex src("src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator();
       ++it)
    out.push_back((*it)[1]);
  return out;
}

bool IsPng(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in && std::string(sig, 8) == std::string("\x89PNG\r\n\x1a\n", 8);
}

// Pixel variance over all channels: a blank (uniform) image has none.
double Variance(const cv::Mat& img) {
  cv::Scalar mean, stddev;
  cv::meanStdDev(img.reshape(1), mean, stddev);
  return stddev[0] * stddev[0];
}

// A closed box mesh (the test sequence's object model), metres, centred at the origin.
Mesh Box(float sx, float sy, float sz) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1 ? 0.5f : -0.5f) * sx, (i & 2 ? 0.5f : -0.5f) * sy,
                            (i & 4 ? 0.5f : -0.5f) * sz);
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.faces.emplace_back(f[0], f[1], f[2]);
    m.faces.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

void ExpectValidImages(const fs::path& out, const std::string& html, size_t at_least) {
  const auto imgs = ReferencedImages(html);
  EXPECT_GE(imgs.size(), at_least);
  for (const auto& rel : imgs) {
    EXPECT_EQ(rel.find("://"), std::string::npos) << rel;
    EXPECT_NE(rel[0], '/') << "absolute link " << rel;
    const fs::path p = out / rel;
    ASSERT_TRUE(fs::exists(p)) << rel;
    EXPECT_TRUE(IsPng(p)) << rel;
    const cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << rel;
    EXPECT_GT(Variance(img), 1.0) << rel << " is blank";
  }
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    test::TestSequenceOptions so;
    so.frames = 12;
    test::MakeTestSequence(seq_, so);
    fs::create_directories(seq_ / "models");
    WritePly(seq_ / "models" / "box.ply", Box(0.27f, 0.27f, 0.1f));
    test::WriteRunFromGroundTruth(seq_, run_);
  }
  test::TempDir tmp_;
  fs::path seq_ = tmp_ / "seq", run_ = tmp_ / "run";
};

TEST_F(ReportTest, RunReportReferencesOnlyValidNonBlankImages) {
  report::ReportOptions o;
  o.gt_sequence = seq_;
  const fs::path out = tmp_ / "report";
  const auto res = report::WriteRunReport(run_, out, o);
  const std::string html = test::ReadFile(out / "index.html");
  // Scene views (4), object views + GT views (8), object in scene, overlays, charts.
  ExpectValidImages(out, html, 14);
  EXPECT_EQ(ReferencedImages(html).size(), res.images.size());
  EXPECT_NE(html.find("Content-Security-Policy"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  for (const char* part : {"img/object1_view3.png", "img/object1_view3_gt.png",
                           "img/scene_overview_maps.png", "img/object1_in_scene.png"})
    EXPECT_NE(html.find(part), std::string::npos) << part;
  // The model quality went into both metrics files.
  for (const fs::path& m : {out / "metrics.json", run_ / "metrics.json"}) {
    const Json j = LoadJsonFile(m);
    ASSERT_TRUE(j.contains("objects")) << m;
    ASSERT_FALSE(j["objects"].empty());
    EXPECT_TRUE(j["objects"][0].contains("model_accuracy_m")) << m;
    EXPECT_TRUE(j["objects"][0]["model_accuracy_m"].is_number()) << j["objects"][0].dump();
  }
  // scripts/test-report-browser.sh opens this report in headless Chromium.
  if (const char* keep = std::getenv("JR_REPORT_KEEP_DIR")) {
    fs::remove_all(keep);
    fs::copy(out, keep, fs::copy_options::recursive);
  }
  EXPECT_THROW(report::WriteRunReport(run_, out, o), Error);  // exists, no force
  o.force = true;
  EXPECT_NO_THROW(report::WriteRunReport(run_, out, o));
}

TEST_F(ReportTest, ChartsAreDrawnWhenMatplotlibIsThere) {
  if (!fs::exists("/usr/bin/python3") ||
      std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3-matplotlib not installed (scripts/test-report-browser.sh installs it)";
  report::ReportOptions o;
  o.gt_sequence = seq_;
  const fs::path out = tmp_ / "report";
  report::WriteRunReport(run_, out, o);
  const std::string html = test::ReadFile(out / "index.html");
  for (const char* c :
       {"charts/keyframes.png", "charts/landmarks.png", "charts/pose_error_trans.png",
        "charts/classification.png", "charts/runtime.png"})
    EXPECT_NE(html.find(c), std::string::npos) << c;
}

TEST_F(ReportTest, MissingPlottingToolDegradesGracefully) {
  report::ReportOptions o;
  o.gt_sequence = seq_;
  o.python = (tmp_ / "no-such-python").string();
  const fs::path out = tmp_ / "report";
  const auto res = report::WriteRunReport(run_, out, o);
  const std::string html = test::ReadFile(out / "index.html");
  EXPECT_NE(html.find("no-such-python not found"), std::string::npos);
  EXPECT_EQ(html.find("charts/keyframes.png"), std::string::npos);
  ExpectValidImages(out, html, 10);  // renderings and overlays still there
  EXPECT_TRUE(fs::exists(out / "charts" / "spec.json"));
}

TEST_F(ReportTest, RunWithMissingPartsSaysWhatIsMissing) {
  // Keep only camera.txt: another system's trajectory.
  for (const char* gone : {"labels", "labels.csv", "keyframes", "objects", "map_stats.csv",
                           "timings.csv", "landmarks.csv", "frames.csv"})
    fs::remove_all(run_ / gone);
  const fs::path out = tmp_ / "report";
  report::ReportOptions o;  // no --gt: config.json still names the sequence for images
  const auto res = report::WriteRunReport(run_, out, o);
  const std::string html = test::ReadFile(out / "index.html");
  EXPECT_NE(html.find("id=\"missing\""), std::string::npos);
  for (const char* what : {"labels.csv missing", "keyframes/ missing", "timings.csv missing",
                           "map_stats.csv missing", "no RUN/metrics.json"})
    EXPECT_NE(html.find(what), std::string::npos) << what;
  EXPECT_FALSE(res.missing.empty());
  ExpectValidImages(out, html, 0);
}

TEST_F(ReportTest, NotARunFolderIsAnError) {
  fs::create_directories(tmp_ / "empty");
  EXPECT_THROW(report::WriteRunReport(tmp_ / "empty", tmp_ / "r", {}), Error);
}

TEST(BatchReport, SortableTableColouredAgainstBaseline) {
  test::TempDir tmp;
  fs::create_directories(tmp / "new");
  fs::create_directories(tmp / "base");
  auto row = [](const std::string& seq, double ate, double f1) {
    return Json{{"id", seq + "-x"},
                {"sequence", seq},
                {"seed", 1},
                {"status", "ok"},
                {"camera", {{"ate_rmse_m", ate}}},
                {"f1", f1}}
        .dump();
  };
  test::WriteFile(tmp / "new" / "results.jsonl",
                  row("a", 0.02, 0.9) + "\n" + row("b", 0.05, 0.5) + "\n{\"torn");
  test::WriteFile(tmp / "base" / "results.jsonl",
                  row("a", 0.01, 0.9) + "\n" + row("b", 0.05, 0.8) + "\n");
  ASSERT_TRUE(report::IsBatchFolder(tmp / "new"));
  report::BatchReportOptions o;
  o.baseline = tmp / "base";
  const auto res = report::WriteBatchReport(tmp / "new", tmp / "out", o);
  const std::string html = test::ReadFile(tmp / "out" / "index.html");
  EXPECT_NE(html.find("camera.ate_rmse_m"), std::string::npos);
  EXPECT_NE(html.find("class=\"grid sortable\""), std::string::npos);
  // a's ATE doubled and b's F1 fell: two cells worse, none better.
  size_t worse = 0, pos = 0;
  while ((pos = html.find("class=\"worse\"", pos)) != std::string::npos) ++worse, ++pos;
  EXPECT_EQ(worse, 2u);
  EXPECT_EQ(html.find("class=\"better\""), std::string::npos);
  EXPECT_EQ(res.warnings.size(), 1u);  // the torn line
  EXPECT_EQ(html.find("http://"), std::string::npos);
  ExpectValidImages(tmp / "out", html, 0);
}

// Without results.jsonl the report reads results.csv, whose text fields are quoted (the
// overrides, a JSON object with commas inside): they are unquoted, and the overrides pair rows
// with the baseline's results.jsonl as the JSON rows do.
TEST(BatchReport, ReadsQuotedResultsCsv) {
  test::TempDir tmp;
  fs::create_directories(tmp / "new");
  fs::create_directories(tmp / "base");
  test::WriteFile(tmp / "new" / "results.csv",
                  "id,sequence,overrides,seed,status,camera.ate_rmse_m\n"
                  "a-x,\"seq_a\",\"{\"\"p.q\"\":1,\"\"r\"\":2}\",1,\"ok\",0.02\n");
  test::WriteFile(tmp / "base" / "results.jsonl", Json{{"id", "a-x"},
                                                       {"sequence", "seq_a"},
                                                       {"overrides", {{"p.q", 1}, {"r", 2}}},
                                                       {"seed", 1},
                                                       {"status", "ok"},
                                                       {"camera", {{"ate_rmse_m", 0.01}}}}
                                                          .dump() +
                                                      "\n");
  report::BatchReportOptions o;
  o.baseline = tmp / "base";
  o.python = "/nonexistent/python";
  const auto res = report::WriteBatchReport(tmp / "new", tmp / "out", o);
  EXPECT_TRUE(res.warnings.empty());
  const std::string html = test::ReadFile(tmp / "out" / "index.html");
  EXPECT_NE(html.find("seq_a"), std::string::npos);
  EXPECT_EQ(html.find("&quot;seq_a"), std::string::npos) << "the CSV quotes are not part of it";
  // Paired with the baseline row: its ATE doubled, one cell coloured worse.
  EXPECT_NE(html.find("class=\"worse\""), std::string::npos) << html;
}

// The end-to-end benchmark's JSON (bench_pipeline --benchmark_out) becomes a table in the batch
// report: one row per benchmark, its label, fps and the *_ms counters; a file that is not a
// benchmark file is listed as missing instead of failing the report.
TEST(BatchReport, BenchmarkJsonBecomesASpeedTable) {
  test::TempDir tmp;
  fs::create_directories(tmp / "b");
  test::WriteFile(tmp / "b" / "results.jsonl",
                  Json{{"id", "a-x"}, {"sequence", "a"}, {"status", "ok"}}.dump() + "\n");
  const Json bench = {
      {"context", {{"date", "2026-12-13T19:40:04+00:00"}, {"host_name", "vm"}, {"num_cpus", 2}}},
      {"benchmarks",
       {{{"name", "BM_Pipeline/1/0/0/2"},
         {"label", "paper_scene1_desk_discrete default async 2t"},
         {"fps", 5.86473},
         {"frontend_median_ms", 99.4566},
         {"iterations", 1}},
        {{"name", "BM_Pipeline/1/1/0/2"},
         {"label", "paper_scene1_desk_discrete fast async 2t"},
         {"fps", 14.3992},
         {"frontend_median_ms", 36.5962},
         {"iterations", 1}}}}};
  test::WriteFile(tmp / "b" / "bench_pipeline.json", bench.dump());
  report::BatchReportOptions o;
  o.python = "/nonexistent/python";  // no charts needed here
  report::WriteBatchReport(tmp / "b", tmp / "out", o);
  const std::string html = test::ReadFile(tmp / "out" / "index.html");
  EXPECT_NE(html.find("End-to-end benchmark"), std::string::npos);
  EXPECT_NE(html.find("paper_scene1_desk_discrete fast async 2t"), std::string::npos);
  EXPECT_NE(html.find("<th>fps</th>"), std::string::npos);
  EXPECT_NE(html.find("<th>frontend_median_ms</th>"), std::string::npos);
  EXPECT_EQ(html.find("<th>iterations</th>"), std::string::npos);
  EXPECT_NE(html.find("14.4"), std::string::npos) << "the fast preset's fps, 4 digits";
  // An explicit --bench that is not a benchmark file: listed as missing, the report is written.
  test::WriteFile(tmp / "notbench.json", "{\"x\": 1}");
  o.bench = tmp / "notbench.json";
  const auto res = report::WriteBatchReport(tmp / "b", tmp / "out2", o);
  bool listed = false;
  for (const auto& m : res.missing)
    listed |= m.find("no \"benchmarks\" array") != std::string::npos;
  EXPECT_TRUE(listed);
  EXPECT_EQ(test::ReadFile(tmp / "out2" / "index.html").find("End-to-end benchmark"),
            std::string::npos);
}

}  // namespace
}  // namespace jr
