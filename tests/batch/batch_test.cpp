// The batch runner end to end with a fake pipeline (fake_run.h): sweeps, --jobs, crashes,
// timeouts, resume after SIGKILL, shards + merge, bad manifests, Slurm script, compare.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <set>
#include <thread>

#include "batch/fake_run.h"
#include "core/error.h"
#include "core/fs.h"
#include "eval/batch/compare.h"
#include "eval/batch/process.h"
#include "eval/batch/runner.h"
#include "io/json.h"
#include "io/sequence.h"
#include "support/run_from_gt.h"
#include "support/test_util.h"

namespace jr {
namespace {
namespace fs = std::filesystem;
using batch::ResultRow;

std::string g_self;  // this test binary, re-invoked as the fake pipeline

class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    jointrecon_ = test::BinDir() / "jointrecon";
    if (!fs::exists(jointrecon_)) GTEST_SKIP() << "jointrecon not built at " << jointrecon_;
    test::TestSequenceOptions so;
    so.frames = 8;
    so.width = 96;
    so.height = 72;
    test::MakeTestSequence(tmp_ / "seqA", so);
    so.frames = 10;
    so.step_m = 0.03;
    test::MakeTestSequence(tmp_ / "seqB", so);
  }
  // A 2-sequence x 3-value sweep.
  fs::path WriteManifest(const std::string& extra = "", const std::string& name = "m.json") {
    const fs::path p = tmp_ / name;
    test::WriteFile(p, R"({"sequences": ["seqA", "seqB"],
                           "grid": {"registration.inlier_ratio": [0.3, 0.4, 0.5]})" +
                           extra + "}");
    return p;
  }
  batch::BatchOptions Options(const fs::path& manifest, const fs::path& out) const {
    batch::BatchOptions o;
    o.manifest = manifest;
    o.out_dir = out;
    o.jointrecon = jointrecon_;
    o.run_command = {g_self, test::kFakeRunFlag};
    o.renderer_version = "test";
    o.progress = false;
    return o;
  }
  static std::string Env(const std::string& prefix = "") {
    return prefix + "JR_BATCH_RUN_COMMAND='" + g_self + " " + test::kFakeRunFlag + "' ";
  }
  fs::path jointrecon_;
  test::TempDir tmp_;
};

// Accuracy metrics of rows by id (timing columns left out).
std::map<std::string, Json> AccuracyById(const std::vector<ResultRow>& rows) {
  std::map<std::string, Json> out;
  for (const auto& r : rows) {
    Json m = r.metrics;
    for (auto it = r.metrics.begin(); it != r.metrics.end(); ++it) {
      if (it.key().rfind("runtime.", 0) == 0) m.erase(it.key());
    }
    out[r.id] = {{"status", r.status}, {"seq", r.sequence}, {"o", r.overrides}, {"m", m}};
  }
  return out;
}

int CountLines(const fs::path& p) {
  const std::string s = test::ReadFile(p);
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST_F(Batch, SweepOfTwoSequencesByThreeValuesWithTwoJobsGivesSixRows) {
  auto o = Options(WriteManifest(), tmp_ / "out");
  o.jobs = 2;
  const batch::BatchResult r = batch::RunBatch(o);
  EXPECT_EQ(r.planned, 6);
  EXPECT_EQ(r.ok, 6);
  EXPECT_EQ(r.failed, 0);
  const auto rows = batch::ReadResults(tmp_ / "out");
  ASSERT_EQ(rows.size(), 6u);
  std::set<std::string> ids;
  std::set<double> ratios;
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].index, static_cast<int>(i));  // final files are in plan order
    EXPECT_TRUE(rows[i].Ok()) << rows[i].reason;
    ids.insert(rows[i].id);
    ratios.insert(rows[i].overrides["registration.inlier_ratio"].get<double>());
    EXPECT_LT(rows[i].metrics["camera.ate_rmse_m"].get<double>(), 1e-6);
    EXPECT_TRUE(fs::exists(tmp_ / "out" / "runs" / rows[i].id / "metrics.json"));
    // The run got the resolved config with the grid value in it.
    const Json cfg = LoadJsonFile(tmp_ / "out" / "configs" / (rows[i].id + ".json"));
    EXPECT_EQ(cfg["registration"]["inlier_ratio"], rows[i].overrides["registration.inlier_ratio"]);
  }
  EXPECT_EQ(ids.size(), 6u);
  EXPECT_EQ(ratios.size(), 3u);
  EXPECT_EQ(rows[0].sequence, "seqA");
  EXPECT_EQ(rows[5].sequence, "seqB");
  EXPECT_EQ(CountLines(tmp_ / "out" / "results.csv"), 7);
  const std::string csv = test::ReadFile(tmp_ / "out" / "results.csv");
  EXPECT_NE(csv.find("camera.ate_rmse_m"), std::string::npos);
  EXPECT_NE(csv.find("registration.inlier_ratio=0.3"), std::string::npos);
  EXPECT_NE(test::ReadFile(tmp_ / "out" / "job.log").find("ok " + rows[0].id), std::string::npos);
  EXPECT_FALSE(fs::exists(tmp_ / "out" / "work" / rows[0].id));
}

// The run command defaults to BA async (a thread per map); batch scoring is deterministic, so
// the batch runs with BA sync unless the manifest or --set asks for another mode.
TEST_F(Batch, RunsWithBaSyncUnlessTheManifestChoosesAMode) {
  Json defaults = Json::parse(test::FakeDefaultConfig());
  defaults["ba"] = {{"mode", "async"}, {"every_keyframes", 1}};
  for (const std::string extra : {"", R"(, "set": ["ba.mode=async"])"}) {
    const fs::path out = tmp_ / (extra.empty() ? "default" : "async");
    auto o = Options(WriteManifest(extra), out);
    o.run_defaults = defaults;
    const batch::BatchResult r = batch::RunBatch(o);
    ASSERT_EQ(r.ok, 6);
    for (const ResultRow& row : batch::ReadResults(out)) {
      const Json cfg = LoadJsonFile(out / "configs" / (row.id + ".json"));
      EXPECT_EQ(cfg["ba"]["mode"], extra.empty() ? "sync" : "async") << row.id;
      EXPECT_EQ(cfg["ba"]["every_keyframes"], 1);
    }
  }
}

TEST_F(Batch, RunIdsAreDeterministicAndDependOnSequenceConfigAndSeed) {
  const auto m = WriteManifest(R"(, "seeds": [1, 2])");
  const auto a = batch::PrepareBatchPlan(Options(m, tmp_ / "a"));
  const auto b = batch::PrepareBatchPlan(Options(m, tmp_ / "b"));
  ASSERT_EQ(a.runs.size(), 12u);
  std::set<std::string> ids;
  for (size_t i = 0; i < a.runs.size(); ++i) {
    EXPECT_EQ(a.runs[i].id, b.runs[i].id);
    ids.insert(a.runs[i].id);
  }
  EXPECT_EQ(ids.size(), 12u);
  EXPECT_EQ(a.fingerprint, b.fingerprint);
  auto o = Options(m, tmp_ / "c");
  o.sets = {"detection.outlier_ratio=0.6"};
  const auto c = batch::PrepareBatchPlan(o);
  EXPECT_NE(c.runs[0].id, a.runs[0].id);
  EXPECT_NE(c.fingerprint, a.fingerprint);
  EXPECT_DOUBLE_EQ(c.runs[0].config["detection"]["outlier_ratio"].get<double>(), 0.6);
  // The cached checksum follows the sequence's content: a changed depth image changes the id.
  EXPECT_TRUE(fs::exists(tmp_ / "a" / "cache" / "checksums"));
  const Sequence seq = Sequence::Open(tmp_ / "seqA");
  const fs::path depth = tmp_ / "seqA" / seq.frame(7).depth_path;
  test::WriteFile(depth, test::ReadFile(tmp_ / "seqA" / seq.frame(0).depth_path));
  fs::last_write_time(depth, fs::last_write_time(depth) + std::chrono::seconds(5));
  const auto d = batch::PrepareBatchPlan(Options(m, tmp_ / "a"));
  EXPECT_NE(d.runs[0].sequence_checksum, a.runs[0].sequence_checksum);
  EXPECT_EQ(d.runs[0].sequence_checksum, seq.Checksum());
  EXPECT_NE(d.runs[0].id, a.runs[0].id);
}

TEST_F(Batch, CrashingRunBecomesAFailedRowAndTheOthersComplete) {
  test::WriteFile(tmp_ / "seqB" / test::kAbortMarker, "");
  auto o = Options(WriteManifest(), tmp_ / "out");
  o.jobs = 2;
  const batch::BatchResult r = batch::RunBatch(o);
  EXPECT_EQ(r.ok, 3);
  EXPECT_EQ(r.failed, 3);
  const auto rows = batch::ReadResults(tmp_ / "out");
  ASSERT_EQ(rows.size(), 6u);
  for (const auto& row : rows) {
    if (row.sequence == "seqA") {
      EXPECT_TRUE(row.Ok()) << row.reason;
    } else {
      EXPECT_EQ(row.status, "failed");
      EXPECT_NE(row.reason.find("SIGABRT"), std::string::npos) << row.reason;
      EXPECT_NE(row.reason.find("assertion failed"), std::string::npos) << row.reason;
      EXPECT_TRUE(row.metrics.empty());
    }
  }
  // --resume reruns only the failed ones.
  fs::remove(tmp_ / "seqB" / test::kAbortMarker);
  o.resume = true;
  const batch::BatchResult r2 = batch::RunBatch(o);
  EXPECT_EQ(r2.skipped, 3);
  EXPECT_EQ(r2.ok, 6);
  EXPECT_EQ(batch::ReadResults(tmp_ / "out").size(), 6u);
}

TEST_F(Batch, TimeoutKillsTheRunAndSaysSo) {
  auto o = Options(WriteManifest(R"(, "set": ["fake.sleep_ms=20000"])"), tmp_ / "out");
  o.timeout_s = 0.3;
  o.jobs = 2;
  const batch::BatchResult r = batch::RunBatch(o);
  EXPECT_EQ(r.failed, 6);
  for (const auto& row : batch::ReadResults(tmp_ / "out")) {
    EXPECT_NE(row.reason.find("timed out"), std::string::npos) << row.reason;
  }
}

TEST_F(Batch, ResumeRefusesAnotherManifestAndAFolderIsNotReusedWithoutResume) {
  auto o = Options(WriteManifest(), tmp_ / "out");
  batch::RunBatch(o);
  try {
    batch::RunBatch(o);
    FAIL() << "reused a folder without --resume";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  auto other = Options(WriteManifest(R"(, "seeds": [7])", "other.json"), tmp_ / "out");
  other.resume = true;
  try {
    batch::RunBatch(other);
    FAIL() << "resumed into a folder of another manifest";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("different manifest"), std::string::npos) << e.what();
  }
  // A run folder whose metrics no longer match its row is rerun.
  const auto rows = batch::ReadResults(tmp_ / "out");
  test::WriteFile(tmp_ / "out" / "runs" / rows[2].id / "metrics.json", "{}");
  o.resume = true;
  const batch::BatchResult r = batch::RunBatch(o);
  EXPECT_EQ(r.skipped, 5);
  EXPECT_EQ(r.ok, 6);
}

TEST_F(Batch, KilledWithSigkillMidBatchAndResumedGivesTheSameRowsWithoutDuplicates) {
  const fs::path manifest = WriteManifest(R"(, "set": ["fake.sleep_ms=400"])");
  // Reference: uninterrupted.
  auto ref = Options(manifest, tmp_ / "ref");
  ref.jobs = 2;
  ASSERT_EQ(batch::RunBatch(ref).ok, 6);

  const fs::path out = tmp_ / "out";
  const std::string cmd = jointrecon_.string() + " batch " + manifest.string() + " --out " +
                          out.string() + " --jobs 2 --quiet";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::setenv("JR_BATCH_RUN_COMMAND", (g_self + " " + test::kFakeRunFlag).c_str(), 1);
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), nullptr);
    ::_exit(127);
  }
  // Bounded wait for at least two rows, then SIGKILL while the next runs are in flight.
  int lines = 0;
  for (int i = 0; i < 600 && lines < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (fs::exists(out / "results.jsonl")) lines = CountLines(out / "results.jsonl");
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_GE(lines, 2);
  const auto partial = batch::ReadResults(out);  // whole rows only, never a torn one
  EXPECT_LT(partial.size(), 6u) << "the batch finished before it was killed";

  std::string log;
  const int rc = test::RunCommand(Env() + cmd + " --resume", &log);
  EXPECT_EQ(rc, 0) << log;
  const auto rows = batch::ReadResults(out);
  ASSERT_EQ(rows.size(), 6u);
  std::set<std::string> ids;
  for (const auto& r : rows) ids.insert(r.id);
  EXPECT_EQ(ids.size(), 6u);
  EXPECT_EQ(AccuracyById(rows), AccuracyById(batch::ReadResults(tmp_ / "ref")));
  EXPECT_EQ(CountLines(out / "results.csv"), 7);
  EXPECT_TRUE(fs::is_empty(out / "work") || !fs::exists(out / "work"));
}

TEST_F(Batch, CliExitsNonZeroWhenARunFailed) {
  test::WriteFile(tmp_ / "seqA" / test::kAbortMarker, "");
  std::string log;
  const int rc =
      test::RunCommand(Env() + jointrecon_.string() + " batch " + WriteManifest().string() +
                           " --out " + (tmp_ / "out").string(),
                       &log);
  EXPECT_EQ(rc, 1) << log;
  EXPECT_NE(log.find("3 ok, 3 failed"), std::string::npos) << log;
  EXPECT_NE(log.find("[3/6]"), std::string::npos) << log;  // progress on stderr
}

TEST_F(Batch, ShardsMergeIntoTheRowsOfAnUnshardedBatch) {
  const fs::path m = WriteManifest();
  auto whole = Options(m, tmp_ / "whole");
  whole.jobs = 2;
  batch::RunBatch(whole);
  for (int i = 0; i < 4; ++i) {
    auto o = Options(m, tmp_ / "sharded");
    o.shard_index = i;
    o.shard_count = 4;
    if (i == 3) {
      EXPECT_THROW(batch::MergeShards(tmp_ / "sharded"), Error);  // shard 3 has not run yet
    }
    EXPECT_EQ(batch::RunBatch(o).planned, i < 2 ? 2 : 1);
  }
  const auto merged = batch::MergeShards(tmp_ / "sharded");
  EXPECT_EQ(merged.size(), 6u);
  EXPECT_EQ(AccuracyById(batch::ReadResults(tmp_ / "sharded")),
            AccuracyById(batch::ReadResults(tmp_ / "whole")));
}

TEST_F(Batch, SlurmEnvironmentSelectsTheShard) {
  ::setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "1", 1);
  int i = -1, n = -1;
  EXPECT_TRUE(batch::ShardFromSlurmEnvironment(&i, &n));
  EXPECT_EQ(i, 2);
  EXPECT_EQ(n, 4);
  ::setenv("SLURM_ARRAY_TASK_ID", "9", 1);
  EXPECT_THROW(batch::ShardFromSlurmEnvironment(&i, &n), Error);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
  EXPECT_FALSE(batch::ShardFromSlurmEnvironment(&i, &n));
}

TEST_F(Batch, EmitsAnArrayScriptWithOneShardPerTask) {
  auto o = Options(WriteManifest(), tmp_ / "out");
  o.sets = {"detection.mode=x y"};
  batch::SlurmOptions so;
  so.tasks = 4;
  EXPECT_EQ(batch::EmitSlurmScript(o, so, tmp_ / "job.sbatch"), 4);
  const std::string s = test::ReadFile(tmp_ / "job.sbatch");
  EXPECT_NE(s.find("#SBATCH --array=0-3"), std::string::npos) << s;
  EXPECT_NE(s.find("--shard \"$task/4\" --resume"), std::string::npos) << s;
  EXPECT_NE(s.find("--set 'detection.mode=x y'"), std::string::npos) << s;
  EXPECT_NE(s.find("batch --merge"), std::string::npos) << s;
  EXPECT_TRUE(fs::exists(tmp_ / "out" / "batch.json"));
  EXPECT_FALSE(fs::exists(tmp_ / "out" / "runs"));  // nothing ran
  // Run as a task outside Slurm, it says how to use it.
  std::string log;
  EXPECT_NE(test::RunCommand("bash " + (tmp_ / "job.sbatch").string(), &log), 0);
  EXPECT_NE(log.find("sbatch"), std::string::npos) << log;
}

// Bad input is rejected before anything runs, with the field named.
TEST_F(Batch, BadManifestsAreRejectedBeforeAnyRunNamingTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"sequences": ["seqA"], "grid": {"registration.inlier_rato": [0.3]}})",
       "registration.inlier_rato"},
      {R"({"sequences": ["seqA"], "grid": {"registration.min_matches": [10, 12.5]}})",
       "grid.registration.min_matches[1]"},
      {R"({"sequences": ["seqA"], "grid": {"registration.inlier_ratio": [0.3, "high"]}})",
       "grid.registration.inlier_ratio[1]"},
      {R"({"sequences": ["seqA", "no_such_seq"]})", "sequences[1]"},
      {R"({"sequences": ["seqA"], "sequence_list": []})", "sequence_list"},
      {R"({"sequences": ["seqA"], "seeds": [1, "two"]})", "seeds[1]"},
      {R"({"sequences": ["seqA"], "grid": {"registration.inlier_ratio": []}})",
       "grid.registration.inlier_ratio"},
      {R"({"sequences": ["seqA"], "config": {"detection": {"outlier": 0.2}}})",
       "detection.outlier"},
      {R"({"sequences": ["seqA"], "set": ["fake.sleep_ms=soon"]})", "set[0]"},
      {R"({"sequences": [{"path": "seqA", "frames": 3}]})", "frames"},
      {R"({"sequences": ["seqA", "seqA"]})", "duplicate"},
      {"{\"sequences\": [\"seqA\"],\n \"grid\": {\"a\": [1,]}}", ":2: not valid JSON"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path m = tmp_ / ("bad" + std::to_string(i) + ".json");
    test::WriteFile(m, cases[i].first);
    const fs::path out = tmp_ / ("out" + std::to_string(i));
    try {
      batch::RunBatch(Options(m, out));
      ADD_FAILURE() << "accepted: " << cases[i].first;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(cases[i].second), std::string::npos)
          << "case " << i << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(m.string()), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out)) << "case " << i << " started something";
  }
  auto o = Options(WriteManifest(), tmp_ / "out");
  o.sets = {"registration.nope=1"};
  EXPECT_THROW(batch::RunBatch(o), Error);
  EXPECT_FALSE(fs::exists(tmp_ / "out"));
  // A run command that cannot say its defaults stops the batch before it starts.
  o.sets.clear();
  o.run_command = {"/bin/false"};
  EXPECT_THROW(batch::RunBatch(o), Error);
  EXPECT_FALSE(fs::exists(tmp_ / "out"));
}

TEST_F(Batch, ScenesAreRenderedOnceIntoTheCache) {
  const fs::path scene = test::SourceDir() / "scenes" / "static_only.json";
  if (!fs::exists(scene)) GTEST_SKIP() << "no shipped scene";
  test::WriteFile(tmp_ / "s.json", R"({"sequences": [{"scene": ")" + scene.string() +
                                       R"(", "frames": 2, "seed": 3}]})");
  auto o = Options(tmp_ / "s.json", tmp_ / "out");
  o.cache_dir = tmp_ / "cache";
  const auto a = batch::PrepareBatchPlan(o);
  ASSERT_EQ(a.runs.size(), 1u);
  EXPECT_TRUE(fs::exists(a.runs[0].sequence_dir / "rgb.txt"));
  EXPECT_EQ(a.runs[0].sequence_dir.parent_path(), tmp_ / "cache");
  const auto t0 = fs::last_write_time(a.runs[0].sequence_dir / "rgb.txt");
  const auto b = batch::PrepareBatchPlan(o);
  EXPECT_EQ(b.runs[0].sequence_dir, a.runs[0].sequence_dir);
  EXPECT_EQ(fs::last_write_time(b.runs[0].sequence_dir / "rgb.txt"), t0);  // not rendered again
  o.renderer_version = "test2";  // a new renderer invalidates the cache
  EXPECT_NE(batch::PrepareBatchPlan(o).runs[0].sequence_dir, a.runs[0].sequence_dir);
  EXPECT_EQ(a.runs[0].sequence->name, "static_only@2#3");
}

TEST(Process, ExitCodesSignalsAndMissingExecutables) {
  batch::ProcessOptions o;
  o.argv = {"/bin/sh", "-c", "exit 3"};
  auto r = batch::RunProcess(o);
  EXPECT_TRUE(r.started);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.Describe(), "exit code 3");
  o.argv = {"sh", "-c", "kill -SEGV $$"};  // searched on PATH
  r = batch::RunProcess(o);
  EXPECT_EQ(r.signal, SIGSEGV);
  EXPECT_NE(r.Describe().find("SIGSEGV"), std::string::npos);
  o.argv = {"/no/such/program"};
  r = batch::RunProcess(o);
  EXPECT_FALSE(r.started);
  EXPECT_NE(r.Describe().find("/no/such/program"), std::string::npos);
}

TEST(Process, TimeoutKillsTheWholeProcessGroup) {
  test::TempDir tmp;
  batch::ProcessOptions o;
  // A grandchild that would outlive its parent: it must die with the group.
  o.argv = {"/bin/sh", "-c",
            "(sleep 30; echo late > " + (tmp / "late").string() + ") & echo $! > " +
                (tmp / "pid").string() + "; sleep 30"};
  o.timeout_s = 0.2;
  o.kill_grace_s = 0.2;
  const auto r = batch::RunProcess(o);
  EXPECT_TRUE(r.timed_out);
  EXPECT_FALSE(r.Ok());
  const int grandchild = std::stoi(test::ReadFile(tmp / "pid"));
  bool gone = false;
  for (int i = 0; i < 200 && !gone; ++i) {  // bounded: reaping by init may take a moment
    gone = ::kill(grandchild, 0) != 0;
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(gone);
}

TEST(Process, TailOfFileKeepsTheLastLines) {
  test::TempDir tmp;
  test::WriteFile(tmp / "e.txt", "a\nb\n\nprogress 10%\rprogress 90%\nlast\n");
  EXPECT_EQ(batch::TailOfFile(tmp / "e.txt", 2), "progress 90% | last");
  EXPECT_EQ(batch::TailOfFile(tmp / "missing.txt"), "");
}

// ---- compare ----

ResultRow Row(const std::string& seq, double ratio, double ate, double fps, int repeat = 0) {
  ResultRow r;
  r.id = seq + std::to_string(ratio) + "_" + std::to_string(repeat);
  r.sequence = seq;
  r.overrides = {{"registration.inlier_ratio", ratio}};
  r.seed = 1;
  r.repeat = repeat;
  r.status = "ok";
  r.metrics = {{"camera.ate_rmse_m", ate},
               {"objects.0.f1", 0.97},
               {"runtime.fps", fps},
               {"maps.0.keyframes", 12}};
  return r;
}

batch::Tolerances TestTolerances() {
  batch::Tolerances t;
  t.rules.push_back({"camera.ate_rmse_m", 0.002, 0.1, -1, false, false});
  t.rules.push_back({"objects.*.f1", 0.01, 0, +1, false, false});
  t.rules.push_back({"runtime.fps", 0, 0.2, +1, true, false});
  return t;
}

TEST(Compare, SelfIsCleanAndAWorsenedMetricIsNamed) {
  const std::vector<ResultRow> base = {Row("a", 0.3, 0.010, 10), Row("a", 0.4, 0.012, 10),
                                       Row("b", 0.3, 0.020, 10)};
  const auto self = batch::CompareResults(base, base, TestTolerances());
  EXPECT_EQ(self.regressions, 0);
  EXPECT_EQ(self.pairs, 3);
  auto worse = base;
  worse[1].metrics["camera.ate_rmse_m"] = 0.020;   // +8 mm > 2 mm + 10%
  worse[2].metrics["camera.ate_rmse_m"] = 0.0215;  // +1.5 mm: within tolerance
  worse[0].metrics["objects.0.f1"] = 0.99;         // better
  worse[0].metrics["maps.0.keyframes"] = 14;       // no rule: reported, not gated
  const auto r = batch::CompareResults(base, worse, TestTolerances());
  EXPECT_EQ(r.regressions, 1);
  EXPECT_EQ(r.better, 1);
  const std::string table = batch::FormatCompare(r, false);
  EXPECT_NE(table.find("REGRESSED camera.ate_rmse_m"), std::string::npos) << table;
  EXPECT_NE(table.find("inlier_ratio\":0.4"), std::string::npos) << table;
  EXPECT_NE(table.find("better"), std::string::npos) << table;
}

TEST(Compare, FailedAndMissingRunsAreRegressionsRuntimeUsesTheMedian) {
  const std::vector<ResultRow> base = {Row("a", 0.3, 0.01, 10, 0), Row("a", 0.3, 0.01, 10, 1),
                                       Row("a", 0.3, 0.01, 10, 2), Row("b", 0.3, 0.01, 10)};
  auto next = base;
  next[0].metrics["runtime.fps"] = 2;  // one slow repeat: the median (10) stays
  EXPECT_EQ(batch::CompareResults(base, next, TestTolerances()).regressions, 0);
  next[1].metrics["runtime.fps"] = 3;  // two of three slow: median 3 < 10 - 20%
  EXPECT_EQ(batch::CompareResults(base, next, TestTolerances()).regressions, 1);
  batch::CompareOptions no_rt;
  no_rt.runtime = false;
  EXPECT_EQ(batch::CompareResults(base, next, TestTolerances(), no_rt).regressions, 0);
  next = base;
  next[3].status = "failed";
  next[3].reason = "run: killed by signal SIGABRT (6)";
  auto r = batch::CompareResults(base, next, TestTolerances());
  EXPECT_EQ(r.regressions, 1);
  EXPECT_NE(batch::FormatCompare(r, false).find("SIGABRT"), std::string::npos);
  next.pop_back();
  r = batch::CompareResults(base, next, TestTolerances());
  EXPECT_EQ(r.regressions, 1);
  EXPECT_NE(batch::FormatCompare(r, false).find("missing"), std::string::npos);
  next = base;
  next[3].metrics["camera.ate_rmse_m"] = nullptr;  // no longer scored
  EXPECT_EQ(batch::CompareResults(base, next, TestTolerances()).regressions, 1);
}

TEST(Compare, HostScaledRunTimesFollowTheHostProbe) {
  batch::Tolerances tol = TestTolerances();
  tol.rules[2].host_scaled = true;  // runtime.fps
  tol.rules.push_back({"runtime.ms_per_frame_median", 0, 0.2, -1, true, true});
  auto row = [](double fps, double probe_ms) {
    ResultRow r = Row("a", 0.3, 0.01, fps);
    r.metrics["runtime.ms_per_frame_median"] = 1000.0 / fps;
    r.metrics["runtime.host_probe_ms"] = probe_ms;
    r.metrics["runtime.host_probe_version"] = 1;
    return r;
  };
  const std::vector<ResultRow> base = {row(10, 15)};
  // The host 1.5x slower (probe 15 -> 22.5 ms) and the runs 1.5x slower: the same code.
  std::vector<ResultRow> slow_host = {row(10 / 1.5, 22.5)};
  auto r = batch::CompareResults(base, slow_host, tol);
  EXPECT_EQ(r.regressions, 0) << batch::FormatCompare(r, true);
  EXPECT_EQ(r.host_scaled_pairs, 1);
  // Unscaled, the same rows are two regressions (fps -33%, ms +50%).
  batch::CompareOptions raw;
  raw.host_scaling = batch::HostScaling::kOff;
  EXPECT_EQ(batch::CompareResults(base, slow_host, tol, raw).regressions, 2);
  // The same host and 1.5x slower runs: a regression of the code, named with its scaling.
  r = batch::CompareResults(base, {row(10 / 1.5, 15)}, tol);
  EXPECT_EQ(r.regressions, 2);
  // A faster host does not hide a slower pipeline: probe 15 -> 10 ms, fps 10 -> 9.
  r = batch::CompareResults(base, {row(9, 10)}, tol);
  EXPECT_EQ(r.regressions, 2) << batch::FormatCompare(r, true);
  const std::string table = batch::FormatCompare(r, false);
  EXPECT_NE(table.find("raw 9 x 0.666667"), std::string::npos) << table;
  // Probes of another version, or a row without one: raw values.
  std::vector<ResultRow> other = {row(10 / 1.5, 22.5)};
  other[0].metrics["runtime.host_probe_version"] = 2;
  r = batch::CompareResults(base, other, tol);
  EXPECT_EQ(r.host_scaled_pairs, 0);
  EXPECT_EQ(r.regressions, 2);
  other[0].metrics.erase("runtime.host_probe_version");
  other[0].metrics.erase("runtime.host_probe_ms");
  EXPECT_EQ(batch::CompareResults(base, other, tol).regressions, 2);
  // Only runtime rules may be host_scaled.
  test::TempDir tmp;
  test::WriteFile(tmp / "t.json",
                  R"({"metrics": {"a.b": {"rel": 0.1, "better": "lower", "host_scaled": true}}})");
  EXPECT_THROW(batch::Tolerances::Load(tmp / "t.json"), Error);
}

// By default one factor scales every pair: the median probe of BASE over that of NEW. A run whose
// own probes caught the host in a fast moment (the other job of the batch idle) is not scaled by
// them alone; a run that is slower than the others on the same host still fails.
TEST(Compare, HostScalingUsesTheBatchMedianProbe) {
  batch::Tolerances tol = TestTolerances();
  tol.rules[2].host_scaled = true;  // runtime.fps
  auto row = [](const std::string& seq, double fps, double probe_ms) {
    ResultRow r = Row(seq, 0.3, 0.01, fps);
    r.metrics["runtime.host_probe_ms"] = probe_ms;
    r.metrics["runtime.host_probe_version"] = 1;
    return r;
  };
  const std::vector<std::string> seqs = {"a", "b", "c", "d", "e"};
  std::vector<ResultRow> base, next;
  for (const auto& q : seqs) base.push_back(row(q, 10, 15));
  // NEW: the host 1.5x slower throughout (probes 22.5 ms, fps 10 -> 6.67), except that run c's
  // probes read 11 ms although it ran as slowly as the others.
  for (const auto& q : seqs) next.push_back(row(q, 10 / 1.5, q == "c" ? 11 : 22.5));
  auto r = batch::CompareResults(base, next, tol);
  EXPECT_EQ(r.regressions, 0) << batch::FormatCompare(r, true);
  EXPECT_EQ(r.host_scaled_pairs, 5);
  EXPECT_DOUBLE_EQ(r.base_probe_ms, 15);
  EXPECT_DOUBLE_EQ(r.new_probe_ms, 22.5);
  EXPECT_DOUBLE_EQ(r.host_speed, 15 / 22.5);
  const std::string table = batch::FormatCompare(r, false);
  EXPECT_NE(table.find("median host probe of BASE, 15 ms, over NEW's, 22.5 ms"), std::string::npos)
      << table;
  // Scaled by its own probes, run c reads as 10 / 1.5 x 11 / 15 = 4.9 fps: a false regression.
  batch::CompareOptions per_run;
  per_run.host_scaling = batch::HostScaling::kPerRun;
  r = batch::CompareResults(base, next, tol, per_run);
  ASSERT_EQ(r.regressions, 1) << batch::FormatCompare(r, true);
  EXPECT_EQ(r.host_speed, 0);
  for (const auto& e : r.entries) {
    if (e.regression) {
      EXPECT_EQ(e.pair.substr(0, 1), "c") << e.pair;
    }
  }
  // Run d 2.25x slower than in BASE on the 1.5x slower host: slower code, found by the batch
  // factor.
  next[3] = row("d", 10 / 2.25, 22.5);
  r = batch::CompareResults(base, next, tol);
  ASSERT_EQ(r.regressions, 1) << batch::FormatCompare(r, true);
  for (const auto& e : r.entries) {
    if (e.regression) {
      EXPECT_EQ(e.pair.substr(0, 1), "d") << e.pair;
    }
  }
  // A failed pair's probes do not count (only ok pairs are scaled).
  next[0].status = "failed";
  next[0].metrics["runtime.host_probe_ms"] = 1;
  r = batch::CompareResults(base, next, tol);
  EXPECT_EQ(r.host_scaled_pairs, 4);
  EXPECT_DOUBLE_EQ(r.new_probe_ms, 22.5);
}

TEST(Compare, TolerancePatternsAndStrictFile) {
  const auto t = TestTolerances();
  ASSERT_NE(t.Find("objects.3.f1"), nullptr);
  EXPECT_EQ(t.Find("objects.3.f1")->pattern, "objects.*.f1");
  EXPECT_EQ(t.Find("objects.3.x.f1"), nullptr);
  EXPECT_EQ(t.Find("maps.0.keyframes"), nullptr);
  test::TempDir tmp;
  test::WriteFile(tmp / "t.json", R"({"metrics": {"a.b": {"abs": 0.1, "better": "sideways"}}})");
  EXPECT_THROW(batch::Tolerances::Load(tmp / "t.json"), Error);
  test::WriteFile(tmp / "t.json", R"({"metrics": {"a.b": {"ab": 0.1, "better": "lower"}}})");
  EXPECT_THROW(batch::Tolerances::Load(tmp / "t.json"), Error);
  // The committed defaults load.
  const auto d = batch::Tolerances::Load(test::SourceDir() / "results" / "tolerances.json");
  EXPECT_NE(d.Find("camera.ate_rmse_m"), nullptr);
}

TEST_F(Batch, CompareCliExitsZeroOnSelfAndOneOnAWorsenedCopy) {
  batch::RunBatch(Options(WriteManifest(), tmp_ / "base"));
  std::string out;
  const std::string cmp = jointrecon_.string() + " compare ";
  EXPECT_EQ(test::RunCommand(cmp + (tmp_ / "base").string() + " " + (tmp_ / "base").string(), &out),
            0)
      << out;
  auto rows = batch::ReadResults(tmp_ / "base");
  rows[4].metrics["camera.ate_rmse_m"] = 0.25;
  fs::create_directories(tmp_ / "worse");
  batch::WriteResultFiles(tmp_ / "worse", rows);
  EXPECT_EQ(
      test::RunCommand(
          cmp + (tmp_ / "base").string() + " " + (tmp_ / "worse" / "results.jsonl").string(), &out),
      1)
      << out;
  EXPECT_NE(out.find("regression: camera.ate_rmse_m of seqB"), std::string::npos) << out;
  // Contradicting host-scaling flags are a usage error (exit 2), not one silently winning.
  const std::string self = (tmp_ / "base").string() + " " + (tmp_ / "base").string();
  EXPECT_EQ(test::RunCommand(cmp + self + " --no-host-scaling --host-scaling run", &out), 2) << out;
  EXPECT_NE(out.find("--no-host-scaling contradicts --host-scaling run"), std::string::npos) << out;
  EXPECT_EQ(test::RunCommand(cmp + self + " --no-host-scaling --host-scaling off", &out), 0) << out;
}

// scripts/perf-gate.py (the nightly's end-to-end benchmark gate) scales fps by the benchmarks'
// host probes when both files have them, like compare.
TEST(PerfGate, HostProbesScaleFpsAndRawFallsBack) {
  test::TempDir tmp;
  auto bench = [](double fps, double probe_ms) {
    Json b = {{"name", "BM_Pipeline/0/0/0/2"}, {"fps", fps}};
    if (probe_ms > 0) {
      b["host_probe_ms"] = probe_ms;
      b["host_probe_version"] = 1;
    }
    return Json{{"context", {{"date", "d"}}}, {"benchmarks", Json::array({b})}}.dump();
  };
  const fs::path base = tmp / "base.json", next = tmp / "new.json";
  test::WriteFile(base, bench(5.0, 20.0));
  const std::string gate = "/usr/bin/python3 " +
                           (test::SourceDir() / "scripts" / "perf-gate.py").string() + " " +
                           base.string() + " " + next.string();
  std::string out;
  // Half the fps on a host half as fast: the same code.
  test::WriteFile(next, bench(2.5, 40.0));
  EXPECT_EQ(test::RunCommand(gate, &out), 0) << out;
  EXPECT_EQ(test::RunCommand(gate + " --no-host-scaling", &out), 1) << out;
  // Half the fps on the same host: slower code.
  test::WriteFile(next, bench(2.5, 20.0));
  EXPECT_EQ(test::RunCommand(gate, &out), 1) << out;
  EXPECT_NE(out.find("SLOWER"), std::string::npos) << out;
  // No probe in NEW: raw counters.
  test::WriteFile(next, bench(2.5, 0));
  EXPECT_EQ(test::RunCommand(gate, &out), 1) << out;
}

}  // namespace
}  // namespace jr

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == jr::test::kFakeRunFlag) {
    try {
      return jr::test::FakeRunMain(argc - 2, argv + 2);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fake run: error: %s\n", e.what());
      return 1;
    }
  }
  jr::g_self = jr::batch::SelfExecutable().string();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
