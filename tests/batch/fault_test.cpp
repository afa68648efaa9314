// Fault injection on the batch runner (issue 10, docs/reliability.md): `jointrecon batch` is
// SIGKILLed at chosen points (JR_BATCH_FAULT, eval/batch/runner.cpp), resumed, and must end with
// exactly the rows of an uninterrupted batch; a torn last row, a full disk (RLIMIT_FSIZE) and
// reusing an output folder without --resume are handled with clear errors.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "batch/fake_run.h"
#include "core/fs.h"
#include "eval/batch/process.h"
#include "eval/batch/results.h"
#include "eval/batch/runner.h"
#include "support/run_from_gt.h"
#include "support/test_util.h"

namespace jr {
namespace {
namespace fs = std::filesystem;
using batch::ResultRow;

// Rows by id without the timing columns (what must not change across a kill and a resume).
std::map<std::string, std::string> RowsById(const std::vector<ResultRow>& rows) {
  std::map<std::string, std::string> out;
  for (const auto& r : rows) {
    Json m = r.metrics;
    for (auto it = r.metrics.begin(); it != r.metrics.end(); ++it) {
      if (it.key().rfind("runtime.", 0) == 0) m.erase(it.key());
    }
    out[r.id] =
        Json{{"index", r.index}, {"status", r.status}, {"seq", r.sequence}, {"o", r.overrides},
             {"m", m},           {"reason", r.reason}}
            .dump();
  }
  return out;
}

// One sequence x four grid values = four runs, rendered and run once for the whole suite.
class BatchFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    test::TestSequenceOptions so;
    so.frames = 5;
    so.width = 96;
    so.height = 72;
    test::MakeTestSequence(tmp_->path() / "seqA", so);
    test::WriteFile(tmp_->path() / "m.json",
                    R"({"sequences": ["seqA"],
                        "grid": {"registration.inlier_ratio": [0.3, 0.4, 0.5, 0.6]}})");
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  void SetUp() override {
    if (!fs::exists(Jointrecon())) GTEST_SKIP() << "jointrecon not built at " << Jointrecon();
  }
  static fs::path Jointrecon() { return test::BinDir() / "jointrecon"; }
  static fs::path Dir() { return tmp_->path(); }
  static std::string Command(const fs::path& out, const std::string& extra) {
    return "JR_BATCH_RUN_COMMAND='" + batch::SelfExecutable().string() + " " + test::kFakeRunFlag +
           "' " + Jointrecon().string() + " batch " + (Dir() / "m.json").string() + " --out " +
           out.string() + " --jobs 1 --quiet " + extra;
  }
  // `jointrecon batch` with the fake pipeline, one job (so the k-th point is deterministic).
  static int Batch(const fs::path& out, const std::string& env, const std::string& extra,
                   std::string* log) {
    return test::RunCommand(env + " " + Command(out, extra) + " 2>&1", log);
  }
  static const std::map<std::string, std::string>& Reference() {
    static std::map<std::string, std::string> ref;
    if (ref.empty()) {
      std::string log;
      EXPECT_EQ(Batch(Dir() / "ref", "", "", &log), 0) << log;
      ref = RowsById(batch::ReadResults(Dir() / "ref"));
      EXPECT_EQ(ref.size(), 4u);
    }
    return ref;
  }
  static test::TempDir* tmp_;
};
test::TempDir* BatchFaults::tmp_ = nullptr;

// SIGKILL at each point, then --resume: the same rows, no duplicates, nothing left in work/.
// 8 kill points in all, counting the torn row and the double kill below.
TEST_F(BatchFaults, KilledAtEachPointAndResumedGivesTheRowsOfAnUninterruptedBatch) {
  const auto& ref = Reference();
  const std::vector<std::string> points = {"config-written:1", "run-done:2",     "eval-done:3",
                                           "renamed:4",        "row-appended:2", "before-finish:1"};
  for (const std::string& point : points) {
    SCOPED_TRACE(point);
    const fs::path out = Dir() / ("out_" + point.substr(0, point.find(':')));
    std::string log;
    EXPECT_EQ(Batch(out, "JR_BATCH_FAULT=" + point, "", &log), 128 + SIGKILL) << log;
    const auto partial = batch::ReadResultsJsonl(out / "results.jsonl");
    const int k = std::stoi(point.substr(point.find(':') + 1));
    const int expected_rows = point.rfind("before-finish", 0) == 0  ? 4
                              : point.rfind("row-appended", 0) == 0 ? k
                                                                    : k - 1;
    EXPECT_EQ(static_cast<int>(partial.size()), expected_rows) << "killed where it should be";
    ASSERT_EQ(Batch(out, "", "--resume", &log), 0) << log;
    const auto rows = batch::ReadResults(out);
    EXPECT_EQ(RowsById(rows), ref);
    EXPECT_EQ(batch::ReadResultsJsonl(out / "results.jsonl").size(), 4u) << "no duplicate rows";
    EXPECT_TRUE(!fs::exists(out / "work") || fs::is_empty(out / "work"));
    for (const auto& r : rows) EXPECT_TRUE(fs::exists(out / "runs" / r.id / "metrics.json"));
  }
}

TEST_F(BatchFaults, ATornLastRowIsDroppedAndItsRunRepeatedOnResume) {
  const auto& ref = Reference();
  const fs::path out = Dir() / "torn";
  std::string log;
  ASSERT_EQ(Batch(out, "JR_BATCH_FAULT=row-appended:2", "", &log), 128 + SIGKILL) << log;
  // What a kill inside the row's write() would leave: half of a third row, no newline.
  const std::string whole = test::ReadFile(Dir() / "ref" / "results.jsonl");
  size_t second_end = whole.find('\n', whole.find('\n') + 1) + 1;
  const std::string third = whole.substr(second_end, whole.find('\n', second_end) - second_end);
  std::ofstream(out / "results.jsonl", std::ios::app) << third.substr(0, third.size() / 2);
  ASSERT_EQ(Batch(out, "", "--resume", &log), 0) << log;
  EXPECT_EQ(RowsById(batch::ReadResults(out)), ref);
  EXPECT_EQ(batch::ReadResultsJsonl(out / "results.jsonl").size(), 4u);
}

TEST_F(BatchFaults, KilledTwiceAndResumedTwice) {
  const auto& ref = Reference();
  const fs::path out = Dir() / "twice";
  std::string log;
  ASSERT_EQ(Batch(out, "JR_BATCH_FAULT=run-done:2", "", &log), 128 + SIGKILL) << log;
  ASSERT_EQ(Batch(out, "JR_BATCH_FAULT=renamed:2", "--resume", &log), 128 + SIGKILL) << log;
  ASSERT_EQ(Batch(out, "", "--resume", &log), 0) << log;
  EXPECT_EQ(RowsById(batch::ReadResults(out)), ref);
}

// A folder of results is never reused without --resume: exit 1, the reason, files untouched.
TEST_F(BatchFaults, AnExistingBatchFolderIsNotOverwrittenWithoutResume) {
  Reference();
  const std::string before = test::ReadFile(Dir() / "ref" / "results.jsonl");
  const std::string csv = test::ReadFile(Dir() / "ref" / "results.csv");
  std::string log;
  EXPECT_EQ(Batch(Dir() / "ref", "", "", &log), 1) << log;
  EXPECT_NE(log.find("--resume"), std::string::npos) << log;
  EXPECT_NE(log.find((Dir() / "ref").string()), std::string::npos) << log;
  EXPECT_EQ(test::ReadFile(Dir() / "ref" / "results.jsonl"), before);
  EXPECT_EQ(test::ReadFile(Dir() / "ref" / "results.csv"), csv);
}

// A folder that is not a batch folder (no batch.json) but holds files is never written into,
// with or without --resume: its files stay as they were and nothing is added. An empty folder is
// a fine --out.
TEST_F(BatchFaults, AFolderThatIsNotABatchFolderIsNotWrittenInto) {
  const fs::path other = Dir() / "not_a_batch";
  fs::create_directories(other);
  test::WriteFile(other / "results.csv", "someone else's table\n");
  for (const std::string extra : {"", "--resume"}) {
    std::string log;
    EXPECT_EQ(Batch(other, "", extra, &log), 1) << log;
    EXPECT_NE(log.find("is not a batch folder"), std::string::npos) << log;
    EXPECT_NE(log.find(other.string()), std::string::npos) << log;
    EXPECT_EQ(test::ReadFile(other / "results.csv"), "someone else's table\n");
    size_t entries = 0;
    for (auto it = fs::directory_iterator(other); it != fs::directory_iterator(); ++it) ++entries;
    EXPECT_EQ(entries, 1u) << "the batch added files to " << other;
  }
  const fs::path empty = Dir() / "empty_out";
  fs::create_directories(empty);
  std::string log;
  EXPECT_EQ(Batch(empty, "", "", &log), 0) << log;
  EXPECT_TRUE(fs::exists(empty / "results.jsonl"));
}

// Disk full: the batch and its runs get RLIMIT_FSIZE (ulimit -f, 1024-byte blocks; SIGXFSZ
// ignored, so a write past the limit fails with EFBIG) below the largest file a run writes. The
// batch must exit 1, say why (the file named), keep only whole rows and never an ok row without
// its run folder; a later --resume with room gives the rows of an uninterrupted batch.
TEST_F(BatchFaults, DiskFullIsAClearErrorAndResumeCompletesTheBatch) {
  const auto& ref = Reference();
  uintmax_t largest_run_file = 0;
  for (const auto& e : fs::recursive_directory_iterator(Dir() / "ref" / "runs")) {
    if (e.is_regular_file())
      largest_run_file = std::max<uintmax_t>(largest_run_file, e.file_size());
  }
  const uintmax_t blocks = largest_run_file / 1024 / 2;
  ASSERT_GE(blocks, 1u) << "run files too small for the limit";
  const fs::path out = Dir() / "full";
  std::string log;
  const int rc = test::RunCommand("bash -c \"trap '' XFSZ; ulimit -f " + std::to_string(blocks) +
                                      "; " + Command(out, "") + "\" 2>&1",
                                  &log);
  EXPECT_EQ(rc, 1) << log;
  std::string all = log;
  const auto rows = batch::ReadResultsJsonl(out / "results.jsonl");  // throws on a torn row
  for (const auto& r : rows) {
    all += r.reason;
    if (r.Ok()) {
      EXPECT_TRUE(fs::exists(out / "runs" / r.id / "metrics.json")) << r.id;
    }
  }
  EXPECT_NE(all.find("File too large"), std::string::npos) << all;
  EXPECT_NE(all.find(out.string()), std::string::npos) << "the file is named: " << all;
  ASSERT_EQ(Batch(out, "", "--resume", &log), 0) << log;
  EXPECT_EQ(RowsById(batch::ReadResults(out)), ref);
}

}  // namespace
}  // namespace jr
