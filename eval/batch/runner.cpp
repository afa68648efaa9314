#include "eval/batch/runner.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"
#include "core/timer.h"
#include "eval/batch/process.h"
#include "io/hash.h"
#include "io/sequence.h"

namespace jr::batch {
namespace fs = std::filesystem;
namespace {

constexpr const char* kRenderedMarker = ".jr-rendered";  // written last into a cached sequence

// Fault injection for the kill-point tests (tests/batch, docs/reliability.md):
// JR_BATCH_FAULT=<point>:<k> SIGKILLs this process the k-th time (1-based, counted over the
// process) it reaches <point>. Points, in the order a run passes them: config-written,
// run-done, eval-done, renamed, row-appended, before-finish. Unset: nothing happens.
void FaultPoint(const char* point) {
  static const std::string spec = [] {
    const char* e = std::getenv("JR_BATCH_FAULT");
    return std::string(e ? e : "");
  }();
  if (spec.empty()) return;
  const size_t colon = spec.rfind(':');
  if (spec.compare(0, colon, point) != 0) return;
  const int k = colon == std::string::npos ? 1 : std::atoi(spec.c_str() + colon + 1);
  static std::mutex mutex;
  static int hits = 0;
  std::lock_guard<std::mutex> lock(mutex);
  if (++hits == k) ::kill(::getpid(), SIGKILL);
}

std::vector<std::string> RunCommandOf(const BatchOptions& o) {
  if (!o.run_command.empty()) return o.run_command;
  return {o.jointrecon.string(), "run"};
}

std::string JoinArgs(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

std::string NowIso() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

fs::path UniqueTempPath(const fs::path& dir, const std::string& stem) {
  static std::atomic<int> counter{0};  // only makes names unique; holds no state of the batch
  return dir / (stem + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
}

// `run SEQ --print-config` prints the resolved default config without opening SEQ; the first
// sequence of the manifest fills the required positional.
Json QueryDefaults(const BatchOptions& o, const Manifest& m) {
  std::vector<std::string> argv = RunCommandOf(o);
  argv.insert(argv.end(), {m.sequences.at(0).path.string(), "--print-config"});
  const fs::path tmp = UniqueTempPath(fs::temp_directory_path(), "jr-batch-defaults");
  ProcessOptions po;
  po.argv = argv;
  po.stdout_path = tmp.string() + ".json";
  po.stderr_path = tmp.string() + ".err";
  po.timeout_s = 60;
  const ProcessResult r = RunProcess(po);
  std::string text, err;
  try {
    text = ReadFileToString(po.stdout_path);
  } catch (const Error&) {
  }
  err = TailOfFile(po.stderr_path);
  std::error_code ec;
  fs::remove(po.stdout_path, ec);
  fs::remove(po.stderr_path, ec);
  JR_CHECK(r.Ok(), "cannot get the pipeline's default config to check the manifest against: `",
           JoinArgs(argv), "` ", r.Describe(), err.empty() ? "" : ": " + err);
  const Json j = ParseJsonText(text, "`" + JoinArgs(argv) + "` output");
  JR_CHECK(j.is_object(), "`", JoinArgs(argv), "` did not print a JSON object");
  return j;
}

std::string SafeName(const std::string& s) {
  std::string out;
  for (char c : s)
    out +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  return out;
}

// Renders a scene into the cache unless an identical render (scene content, seed, frames, noise,
// renderer version) is already there. Concurrent batches (Slurm shards) may race: each renders
// into its own temporary folder and the first rename wins.
fs::path RenderCached(const SequenceSpec& s, const BatchOptions& o, const fs::path& cache_dir) {
  Hasher h;
  h.Update(ReadFileToString(s.path));
  h.Update("|renderer=" + o.renderer_version);
  h.Update("|seed=" + (s.render_seed ? std::to_string(*s.render_seed) : std::string("scene")));
  h.Update("|frames=" + (s.frames ? std::to_string(*s.frames) : std::string("all")));
  h.Update(s.noise ? "|noise" : "|no-noise");
  const fs::path dir = cache_dir / (SafeName(s.path.stem().string()) + "-" + h.HexDigest());
  if (fs::exists(dir / kRenderedMarker)) return dir;
  fs::create_directories(cache_dir);
  const fs::path tmp = UniqueTempPath(cache_dir, dir.filename().string());
  std::vector<std::string> argv = {o.jointrecon.string(), "render", s.path.string(), "--out",
                                   tmp.string(),          "--quiet"};
  if (s.render_seed) argv.insert(argv.end(), {"--seed", std::to_string(*s.render_seed)});
  if (s.frames) argv.insert(argv.end(), {"--frames", std::to_string(*s.frames)});
  if (!s.noise) argv.push_back("--no-noise");
  LogInfo("batch: rendering ", s.path.string(), " into ", dir.string());
  ProcessOptions po;
  po.argv = argv;
  po.stdout_path = dir.string() + ".render.log";
  po.stderr_path = po.stdout_path;
  const ProcessResult r = RunProcess(po);
  if (!r.Ok()) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    JR_FAIL("rendering ", s.path.string(), " failed: ", r.Describe(), ": ",
            TailOfFile(po.stdout_path));
  }
  WriteFileAtomic(tmp / kRenderedMarker, JoinArgs(argv) + "\n");
  std::error_code ec;
  fs::rename(tmp, dir, ec);
  if (ec) {  // another process got there first: use its render
    fs::remove_all(tmp, ec);
    JR_CHECK(fs::exists(dir / kRenderedMarker), "cannot move ", tmp.string(), " to ", dir.string());
  }
  return dir;
}

// The sequence checksum reads every image (about 2 s for 60 frames at 640x480 here), so it is
// cached under CACHE/checksums/, keyed by the folder and validated by the size and mtime of every
// file it covers: a second batch over the same sequence pays only for the stat calls.
std::string CachedChecksum(const fs::path& dir, const fs::path& cache_dir) {
  const Sequence seq = Sequence::Open(dir);
  Hasher sig;
  auto add = [&](const fs::path& p) {
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    const auto mtime = fs::last_write_time(p, ec).time_since_epoch().count();
    sig.Update(p.string() + "|" + std::to_string(ec ? -1 : static_cast<long long>(size)) + "|" +
               std::to_string(mtime) + "\n");
  };
  for (const char* f : {"sequence.json", "rgb.txt", "depth.txt"}) add(dir / f);
  for (const auto& fe : seq.frames()) {
    add(dir / fe.rgb_path);
    add(dir / fe.depth_path);
  }
  const fs::path entry =
      cache_dir / "checksums" / (HashHex(fs::absolute(dir).lexically_normal().string()) + ".json");
  std::error_code ec;
  if (fs::exists(entry, ec)) {
    try {
      const Json j = LoadJsonFile(entry);
      if (j.value("signature", std::string()) == sig.HexDigest()) {
        return j.at("checksum").get<std::string>();
      }
    } catch (const std::exception&) {
      // A damaged cache entry is recomputed.
    }
  }
  const std::string checksum = seq.Checksum();
  fs::create_directories(entry.parent_path(), ec);
  try {
    WriteFileAtomic(entry, DumpJson({{"path", fs::absolute(dir).string()},
                                     {"signature", sig.HexDigest()},
                                     {"checksum", checksum}}));
  } catch (const Error& e) {
    LogWarn("batch: cannot cache the checksum of ", dir.string(), ": ", e.what());
  }
  return checksum;
}

fs::path CacheDirOf(const BatchOptions& o, const Manifest& m) {
  if (!o.cache_dir.empty()) return fs::absolute(o.cache_dir);
  if (!m.cache_dir.empty()) return m.cache_dir;
  return fs::absolute(o.out_dir) / "cache";
}

Json BatchJson(const BatchPlan& plan, const BatchOptions& o) {
  Json runs = Json::array();
  for (const auto& r : plan.runs) {
    runs.push_back({{"id", r.id},
                    {"index", r.index},
                    {"sequence", r.sequence->name},
                    {"overrides", r.overrides},
                    {"seed", r.seed ? Json(*r.seed) : Json()},
                    {"repeat", r.repeat}});
  }
  return {{"fingerprint", plan.fingerprint},
          {"manifest_file", plan.manifest.file.string()},
          {"manifest", plan.manifest.canonical},
          {"set", o.sets},
          {"runs", runs}};
}

// DIR/batch.json ties the folder to one manifest: a different manifest is refused.
// A folder that is not a batch folder is never written into: it may hold someone's files (a
// results.csv of another tool). Empty folders are fine (mktemp -d); "cache" (the default scene
// cache, made before batch.json) and batch.json.tmp.* are what a concurrent shard or a batch
// stopped before batch.json leaves. Checked before anything is made.
void CheckOutFolder(const fs::path& out_dir) {
  const fs::path out = fs::absolute(out_dir);
  const fs::path bj = out / "batch.json";
  if (!fs::exists(bj) && fs::is_directory(out)) {
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string name = e.path().filename().string();
      JR_CHECK(name == "cache" || name.rfind("batch.json.tmp.", 0) == 0, out.string(),
               " exists and is not a batch folder (no batch.json; it holds ", name,
               "); use another --out, or an empty folder");
    }
  }
  JR_CHECK(!fs::exists(out) || fs::is_directory(out), out.string(), " exists and is not a folder");
}

void EnsureBatchJson(const BatchPlan& plan, const BatchOptions& o) {
  const fs::path out = fs::absolute(o.out_dir);
  const fs::path bj = out / "batch.json";
  fs::create_directories(out);
  if (fs::exists(bj)) {
    const Json j = LoadJsonFile(bj);
    const std::string fp = j.value("fingerprint", std::string());
    JR_CHECK(fp == plan.fingerprint, out.string(),
             " holds a batch made from a different manifest or --set (fingerprint ", fp,
             ", this one gives ", plan.fingerprint, "); use another --out folder");
    return;
  }
  WriteFileAtomic(bj, DumpJson(BatchJson(plan, o)));
}

std::string HashOfFile(const fs::path& p) { return HashHex(ReadFileToString(p)); }

bool RowVerifies(const ResultRow& row, const fs::path& out) {
  if (!row.Ok()) return false;
  const fs::path m = out / "runs" / row.id / "metrics.json";
  std::error_code ec;
  if (!fs::exists(m, ec)) return false;
  try {
    return HashOfFile(m) == row.metrics_hash;
  } catch (const Error&) {
    return false;
  }
}

class JobLog {
 public:
  explicit JobLog(const fs::path& p) : out_(p, std::ios::app) {
    JR_CHECK(out_, p.string(), ": cannot open the job log");
  }
  void Line(const std::string& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    out_ << NowIso() << " " << s << "\n";
    out_.flush();
  }

 private:
  std::mutex mutex_;
  std::ofstream out_;
};

struct RunOutcome {
  ResultRow row;
  double children_s = 0;
};

RunOutcome ExecuteRun(const PlannedRun& run, const BatchPlan& plan, const BatchOptions& o,
                      JobLog& log) {
  const fs::path out = fs::absolute(o.out_dir);
  const fs::path work = out / "work" / run.id, final_dir = out / "runs" / run.id;
  const fs::path logs = out / "logs", cfg = out / "configs" / (run.id + ".json");
  std::error_code ec;
  fs::remove_all(work, ec);
  fs::remove_all(final_dir, ec);
  fs::create_directories(work.parent_path());
  WriteFileAtomic(cfg, DumpJson(run.config));
  FaultPoint("config-written");

  RunOutcome res;
  ResultRow& row = res.row;
  row.id = run.id;
  row.index = run.index;
  row.sequence = run.sequence->name;
  row.sequence_checksum = run.sequence_checksum;
  row.overrides = run.overrides;
  row.seed = run.seed;
  row.repeat = run.repeat;
  row.status = "failed";

  const double timeout = o.timeout_s > 0 ? o.timeout_s : plan.manifest.timeout_s;
  std::vector<std::string> argv = RunCommandOf(o);
  argv.insert(argv.end(),
              {run.sequence_dir.string(), "--out", work.string(), "--config", cfg.string()});
  if (run.seed) argv.insert(argv.end(), {"--seed", std::to_string(*run.seed)});
  log.Line("start " + run.id + " " + run.sequence->name + " " + FormatOverrides(run.overrides) +
           " seed=" + (run.seed ? std::to_string(*run.seed) : "default") + ": " + JoinArgs(argv));
  ProcessOptions po;
  po.argv = argv;
  po.stdout_path = logs / (run.id + ".run.stdout");
  po.stderr_path = logs / (run.id + ".run.stderr");
  po.timeout_s = timeout;
  const ProcessResult pr = RunProcess(po);
  FaultPoint("run-done");
  row.run_time_s = pr.wall_s;
  res.children_s += pr.wall_s;
  auto tail = [](const ProcessOptions& p) {
    std::string t = TailOfFile(p.stderr_path);
    return t.empty() ? TailOfFile(p.stdout_path) : t;
  };
  if (!pr.Ok()) {
    const std::string t = tail(po);
    row.reason = "run: " + pr.Describe() + (t.empty() ? "" : ": " + t);
  } else {
    std::vector<std::string> eargv = {o.jointrecon.string(),     "eval",   work.string(), "--gt",
                                      run.sequence_dir.string(), "--quiet"};
    eargv.insert(eargv.end(), plan.manifest.eval_args.begin(), plan.manifest.eval_args.end());
    ProcessOptions eo;
    eo.argv = eargv;
    eo.stdout_path = logs / (run.id + ".eval.stdout");
    eo.stderr_path = logs / (run.id + ".eval.stderr");
    eo.timeout_s = timeout > 0 ? std::max(1.0, timeout - pr.wall_s) : 0;
    const ProcessResult er = RunProcess(eo);
    row.eval_time_s = er.wall_s;
    res.children_s += er.wall_s;
    if (!er.Ok()) {
      const std::string t = tail(eo);
      row.reason = "eval: " + er.Describe() + (t.empty() ? "" : ": " + t);
    } else {
      try {
        const fs::path mfile = work / "metrics.json";
        row.metrics = FlattenMetrics(LoadJsonFile(mfile));
        FaultPoint("eval-done");
        fs::rename(work, final_dir);
        FaultPoint("renamed");
        row.metrics_hash = HashOfFile(final_dir / "metrics.json");
        row.status = "ok";
      } catch (const std::exception& e) {
        row.reason = std::string("collecting the results: ") + e.what();
        row.metrics = Json::object();
      }
    }
  }
  row.wall_time_s = row.run_time_s + row.eval_time_s;
  log.Line((row.Ok() ? "ok " : "failed ") + run.id + " " + std::to_string(row.wall_time_s) + " s" +
           (row.Ok() ? "" : ": " + row.reason));
  return res;
}

}  // namespace

void BatchOptions::Check() const {
  JR_CHECK(!manifest.empty(), "batch: the manifest is required");
  JR_CHECK(!out_dir.empty(), "batch: --out DIR is required");
  JR_CHECK(jobs >= 1 && jobs <= 256, "batch: --jobs must be in [1, 256]");
  JR_CHECK(shard_count >= 1 && shard_index >= 0 && shard_index < shard_count,
           "batch: --shard must be i/N with 0 <= i < N");
  JR_CHECK(timeout_s >= 0, "batch: --timeout must be >= 0");
  JR_CHECK(!jointrecon.empty(), "batch: the jointrecon binary is not set");
}

BatchPlan PrepareBatchPlan(const BatchOptions& o) {
  o.Check();
  BatchPlan plan;
  plan.manifest = LoadManifest(o.manifest);
  const Manifest& m = plan.manifest;
  plan.defaults = o.run_defaults ? *o.run_defaults : QueryDefaults(o, m);
  // Batch scoring is deterministic: BA runs on the tracking thread (`sync`) unless the manifest or
  // --set chooses another mode (the run command's own default is `async`, a thread per map).
  if (plan.defaults.contains("ba") && plan.defaults["ba"].is_object() &&
      plan.defaults["ba"].contains("mode"))
    plan.defaults["ba"]["mode"] = "sync";
  // Every config first: unknown keys and wrong types fail before anything is rendered or run.
  const std::vector<Json> points = ExpandGrid(m);
  std::vector<Json> configs;
  for (const Json& p : points) configs.push_back(ResolveConfig(plan.defaults, m, p, o.sets));

  const fs::path cache = CacheDirOf(o, m);
  std::vector<fs::path> dirs;
  std::vector<std::string> checksums;
  for (const auto& s : m.sequences) {
    dirs.push_back(s.is_scene ? RenderCached(s, o, cache) : s.path);
    checksums.push_back(CachedChecksum(dirs.back(), cache));
  }

  Hasher fp;
  fp.Update(m.canonical.dump());
  for (const auto& s : o.sets) fp.Update("|set " + s);
  for (size_t si = 0; si < m.sequences.size(); ++si) {
    for (size_t pi = 0; pi < points.size(); ++pi) {
      for (const auto& seed : m.seeds) {
        for (int rep = 0; rep < m.repeats; ++rep) {
          PlannedRun r;
          r.index = static_cast<int>(plan.runs.size());
          r.sequence = &m.sequences[si];
          r.sequence_dir = dirs[si];
          r.sequence_checksum = checksums[si];
          r.overrides = points[pi];
          r.seed = seed;
          r.repeat = rep;
          r.config = configs[pi];
          Hasher h;
          h.Update(checksums[si] + "\n" + configs[pi].dump() + "\n" +
                   (seed ? std::to_string(*seed) : std::string("default")) + "\n" +
                   std::to_string(rep));
          r.id = SafeName(m.sequences[si].name) + "-" + h.HexDigest().substr(0, 12);
          fp.Update("|" + r.id);
          plan.runs.push_back(std::move(r));
        }
      }
    }
  }
  plan.fingerprint = fp.HexDigest();
  return plan;
}

BatchResult RunBatch(const BatchOptions& o) {
  Timer timer;
  CheckOutFolder(o.out_dir);
  const BatchPlan plan = PrepareBatchPlan(o);
  const fs::path out = fs::absolute(o.out_dir);
  EnsureBatchJson(plan, o);
  BatchResult result;
  result.results_dir =
      o.shard_count > 1
          ? out / "shards" /
                (std::to_string(o.shard_index) + "-of-" + std::to_string(o.shard_count))
          : out;
  const fs::path scope = result.results_dir;
  fs::create_directories(scope);
  fs::create_directories(out / "logs");
  fs::create_directories(out / "configs");
  fs::create_directories(out / "runs");
  const bool had_results = fs::exists(scope / "results.jsonl");
  JR_CHECK(o.resume || !had_results, scope.string(),
           " already holds results of this batch; pass --resume to continue it, or use another "
           "--out");

  std::vector<const PlannedRun*> mine;
  std::set<std::string> my_ids;
  for (const auto& r : plan.runs) {
    if (r.index % o.shard_count != o.shard_index) continue;
    mine.push_back(&r);
    my_ids.insert(r.id);
  }
  result.planned = static_cast<int>(mine.size());

  // --resume keeps the rows whose outputs verify; everything else runs again.
  std::map<std::string, ResultRow> kept;
  if (had_results) {
    for (auto& row : ReadResultsJsonl(scope / "results.jsonl")) {
      if (my_ids.count(row.id) && RowVerifies(row, out)) kept[row.id] = row;
    }
  }
  std::vector<ResultRow> kept_rows;
  std::vector<const PlannedRun*> todo;
  for (const PlannedRun* r : mine) {
    auto it = kept.find(r->id);
    if (it != kept.end()) {
      kept_rows.push_back(it->second);
    } else {
      todo.push_back(r);
    }
  }
  result.skipped = static_cast<int>(kept_rows.size());
  ResultSink sink(scope, kept_rows);
  JobLog log(scope / "job.log");
  log.Line("batch " + plan.manifest.file.string() + " fingerprint " + plan.fingerprint + ": " +
           std::to_string(mine.size()) + " runs in this shard, " + std::to_string(todo.size()) +
           " to run, " + std::to_string(result.skipped) + " kept, jobs " + std::to_string(o.jobs));
  if (o.progress) {
    LogInfo("batch: ", todo.size(), " runs to do (", result.skipped, " already done) with ", o.jobs,
            " jobs, results in ", scope.string());
  }

  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex mutex;
  double children_s = 0;
  std::exception_ptr error;
  auto worker = [&]() {
    while (true) {
      const size_t k = next++;
      if (k >= todo.size()) return;
      try {
        RunOutcome oc = ExecuteRun(*todo[k], plan, o, log);
        sink.Append(oc.row);
        FaultPoint("row-appended");
        const int d = ++done;
        std::lock_guard<std::mutex> lock(mutex);
        children_s += oc.children_s;
        if (o.progress) {
          LogInfo("batch: [", d, "/", todo.size(), "] ", oc.row.status, " ", oc.row.id, " ",
                  FormatOverrides(oc.row.overrides), " ", oc.row.wall_time_s, " s",
                  oc.row.Ok() ? "" : ": " + oc.row.reason);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next = todo.size();  // bookkeeping failed (e.g. disk full): stop taking new runs
      }
    }
  };
  std::vector<std::thread> threads;
  const int n_threads = std::max(1, std::min<int>(o.jobs, static_cast<int>(todo.size())));
  for (int t = 0; t < n_threads; ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  FaultPoint("before-finish");
  sink.Finish();

  for (const auto& row : sink.rows()) {
    if (row.Ok()) {
      ++result.ok;
    } else {
      ++result.failed;
      result.failed_ids.push_back(row.id);
    }
  }
  result.children_s = children_s;
  result.wall_s = timer.ElapsedMs() / 1000;
  log.Line("done: " + std::to_string(result.ok) + " ok, " + std::to_string(result.failed) +
           " failed, " + std::to_string(result.wall_s) + " s");
  return result;
}

std::vector<ResultRow> MergeShards(const fs::path& out_dir) {
  const fs::path out = fs::absolute(out_dir);
  const fs::path bj = out / "batch.json";
  JR_CHECK(fs::exists(bj), out.string(), ": not a batch folder (no batch.json)");
  const Json batch = LoadJsonFile(bj);
  JR_CHECK(batch.contains("runs") && batch["runs"].is_array(), bj.string(), ": no runs list");
  std::vector<std::string> ids;
  for (const auto& r : batch["runs"]) ids.push_back(r.at("id").get<std::string>());
  const fs::path shards = out / "shards";
  JR_CHECK(fs::is_directory(shards), out.string(), ": no shards/ folder to merge");
  int count = -1;
  std::set<int> seen_shards;
  std::map<std::string, ResultRow> by_id;
  std::string job_log;
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(shards)) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  for (const auto& d : dirs) {
    const std::string name = d.filename().string();
    int i = -1, n = -1;
    char tail = 0;
    JR_CHECK(std::sscanf(name.c_str(), "%d-of-%d%c", &i, &n, &tail) == 2 && i >= 0 && i < n,
             d.string(), ": not a shard folder (expected <i>-of-<N>)");
    JR_CHECK(count < 0 || count == n, shards.string(), ": shards of different counts (", count,
             " and ", n, "): remove the stale ones");
    count = n;
    seen_shards.insert(i);
    if (!fs::exists(d / "results.jsonl")) continue;
    for (auto& row : ReadResultsJsonl(d / "results.jsonl")) {
      auto it = by_id.find(row.id);
      if (it == by_id.end() || (!it->second.Ok() && row.Ok())) by_id[row.id] = row;
    }
    if (fs::exists(d / "job.log")) job_log += ReadFileToString(d / "job.log");
  }
  JR_CHECK(count > 0, shards.string(), ": no shard folders");
  std::vector<ResultRow> rows;
  std::vector<std::string> missing;
  for (const auto& id : ids) {
    auto it = by_id.find(id);
    if (it == by_id.end()) {
      missing.push_back(id);
    } else {
      rows.push_back(it->second);
    }
  }
  for (const auto& [id, row] : by_id) {
    JR_CHECK(std::find(ids.begin(), ids.end(), id) != ids.end(), shards.string(), ": row ", id,
             " is not a run of this batch");
  }
  if (!missing.empty()) {
    std::string absent;
    for (int i = 0; i < count; ++i) {
      if (!seen_shards.count(i) ||
          !fs::exists(shards / (std::to_string(i) + "-of-" + std::to_string(count)) /
                      "results.jsonl")) {
        absent += " " + std::to_string(i);
      }
    }
    JR_FAIL("merge ", out.string(), ": ", missing.size(), " of ", ids.size(),
            " runs have no row (first: ", missing[0], ")",
            absent.empty() ? "" : "; shards without results:" + absent);
  }
  WriteResultFiles(out, rows);
  WriteFileAtomic(out / "job.log", job_log);
  return rows;
}

bool ShardFromSlurmEnvironment(int* index, int* count) {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  const char* n = std::getenv("SLURM_ARRAY_TASK_COUNT");
  if (!id || !n) return false;
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  const int i = std::atoi(id) - (min ? std::atoi(min) : 0);
  const int c = std::atoi(n);
  JR_CHECK(c >= 1 && i >= 0 && i < c, "SLURM_ARRAY_TASK_ID=", id, " / SLURM_ARRAY_TASK_COUNT=", n,
           " do not give a shard i/N with 0 <= i < N (arrays must be contiguous)");
  *index = i;
  *count = c;
  return true;
}

namespace {
std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

int EmitSlurmScript(const BatchOptions& o, const SlurmOptions& slurm, const fs::path& script) {
  CheckOutFolder(o.out_dir);
  const BatchPlan plan = PrepareBatchPlan(o);
  EnsureBatchJson(plan, o);
  const fs::path out = fs::absolute(o.out_dir);
  fs::create_directories(out / "slurm");
  const int runs = static_cast<int>(plan.runs.size());
  const int tasks =
      std::max(1, std::min(slurm.tasks > 0 ? slurm.tasks : runs, std::min(runs, 1000)));
  const std::string name = "jr-" + SafeName(plan.manifest.name);
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Generated by `jointrecon batch --emit-slurm` (docs/batch.md): " << runs << " runs of "
    << plan.manifest.file.string() << " in " << tasks << " array tasks.\n"
    << "#   submit the array and the merge job:  bash " << ShellQuote(fs::absolute(script).string())
    << " --submit\n"
    << "#   or only the array:                   sbatch "
    << ShellQuote(fs::absolute(script).string()) << "   (then: jointrecon batch --merge "
    << ShellQuote(out.string()) << ")\n"
    << "#SBATCH --job-name=" << name << "\n"
    << "#SBATCH --array=0-" << tasks - 1 << "\n"
    << "#SBATCH --output=" << (out / "slurm").string() << "/task-%A_%a.out\n"
    << "#SBATCH --cpus-per-task=" << slurm.cpus_per_task << "\n";
  if (!slurm.partition.empty()) s << "#SBATCH --partition=" << slurm.partition << "\n";
  if (!slurm.time_limit.empty()) s << "#SBATCH --time=" << slurm.time_limit << "\n";
  s << "set -euo pipefail\n"
    << "JR=" << ShellQuote(o.jointrecon.string()) << "\n"
    << "MANIFEST=" << ShellQuote(plan.manifest.file.string()) << "\n"
    << "OUT=" << ShellQuote(out.string()) << "\n";
  if (!o.run_command.empty()) {
    s << "export JR_BATCH_RUN_COMMAND=" << ShellQuote(JoinArgs(o.run_command)) << "\n";
  }
  s << "if [ \"${1:-}\" = \"--submit\" ]; then\n"
    << "  array=$(sbatch --parsable \"$0\")\n"
    << "  array=${array%%;*}\n"
    << "  merge=$(sbatch --parsable --dependency=afterany:\"$array\" --job-name=" << name
    << "-merge --output=\"$OUT/slurm/merge-%j.out\" --wrap \"$(printf '%q ' \"$JR\" batch "
       "--merge \"$OUT\")\")\n"
    << "  echo \"array_job=$array merge_job=${merge%%;*}\"\n"
    << "  exit 0\n"
    << "fi\n"
    << ": \"${SLURM_ARRAY_TASK_ID:?run with sbatch, or: bash $0 --submit}\"\n"
    << "task=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))\n"
    << "exec \"$JR\" batch \"$MANIFEST\" --out \"$OUT\" --shard \"$task/" << tasks
    << "\" --resume --jobs " << slurm.cpus_per_task << " --cache "
    << ShellQuote(CacheDirOf(o, plan.manifest).string());
  if (o.timeout_s > 0) s << " --timeout " << o.timeout_s;
  for (const auto& set : o.sets) s << " --set " << ShellQuote(set);
  s << "\n";
  WriteFileAtomic(script, s.str());
  fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add);
  return tasks;
}

}  // namespace jr::batch
