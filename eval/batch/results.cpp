#include "eval/batch/results.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"

namespace jr::batch {
namespace fs = std::filesystem;
namespace {

void FlattenInto(const Json& j, const std::string& prefix, Json& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    const Json& v = it.value();
    // Where the files were, not how well the run did: paths differ between identical runs.
    if (prefix.empty() && (it.key() == "warnings" || it.key() == "run" || it.key() == "sequence" ||
                           it.key() == "side_files" || it.key() == "format")) {
      continue;
    }
    if (v.is_object()) {
      FlattenInto(v, key, out);
    } else if (v.is_array()) {
      for (size_t i = 0; i < v.size(); ++i) {
        if (v[i].is_object()) FlattenInto(v[i], key + "." + std::to_string(i), out);
      }
    } else {
      out[key] = v;
    }
  }
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string CsvValue(const Json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return CsvField(v.get<std::string>());
  return CsvField(v.dump());
}

std::string Number(double x) {
  std::ostringstream os;
  os.precision(6);
  os << std::fixed << x;
  return os.str();
}

}  // namespace

Json ResultRow::ToJson() const {
  Json j = {{"id", id},
            {"index", index},
            {"sequence", sequence},
            {"sequence_checksum", sequence_checksum},
            {"overrides", overrides},
            {"seed", seed ? Json(*seed) : Json()},
            {"repeat", repeat},
            {"status", status},
            {"reason", reason},
            {"wall_time_s", wall_time_s},
            {"run_time_s", run_time_s},
            {"eval_time_s", eval_time_s},
            {"metrics_hash", metrics_hash},
            {"metrics", metrics}};
  return j;
}

ResultRow ResultRow::FromJson(const Json& j, const std::string& where) {
  JsonFields f(j, where);
  ResultRow r;
  r.id = f.String("id");
  r.index = static_cast<int>(f.Int("index"));
  r.sequence = f.String("sequence");
  r.sequence_checksum = f.String("sequence_checksum", "");
  r.overrides = f.Raw("overrides");
  JR_CHECK(r.overrides.is_object(), f.Where("overrides"), ": expected an object");
  const Json& seed = f.Raw("seed");
  JR_CHECK(seed.is_null() || seed.is_number_integer(), f.Where("seed"),
           ": expected an integer or null");
  if (!seed.is_null()) r.seed = seed.get<int64_t>();
  r.repeat = static_cast<int>(f.Int("repeat", 0));
  r.status = f.String("status");
  JR_CHECK(r.status == "ok" || r.status == "failed", f.Where("status"),
           ": expected \"ok\" or \"failed\"");
  r.reason = f.String("reason", "");
  r.wall_time_s = f.Number("wall_time_s", 0);
  r.run_time_s = f.Number("run_time_s", 0);
  r.eval_time_s = f.Number("eval_time_s", 0);
  r.metrics_hash = f.String("metrics_hash", "");
  r.metrics = f.Has("metrics") ? f.Raw("metrics") : Json::object();
  JR_CHECK(r.metrics.is_object(), f.Where("metrics"), ": expected an object");
  f.Finish();
  return r;
}

std::string ResultRow::PairKey() const {
  return sequence + " " + (overrides.empty() ? std::string("(defaults)") : overrides.dump()) +
         " seed=" + (seed ? std::to_string(*seed) : std::string("default"));
}

Json FlattenMetrics(const Json& metrics) {
  Json out = Json::object();
  if (metrics.is_object()) FlattenInto(metrics, "", out);
  return out;
}

std::vector<ResultRow> ReadResultsJsonl(const fs::path& path) {
  const std::string text = ReadFileToString(path);
  std::vector<ResultRow> rows;
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) lines.push_back(line);
  const bool last_complete = !text.empty() && text.back() == '\n';
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const std::string where = path.string() + ":" + std::to_string(i + 1);
    Json j;
    try {
      j = Json::parse(lines[i]);
    } catch (const Json::exception&) {
      if (i + 1 == lines.size() && !last_complete) {
        LogWarn(where, ": dropping a torn last line (the batch was killed while writing it)");
        continue;
      }
      JR_FAIL(where, ": not a JSON result row");
    }
    rows.push_back(ResultRow::FromJson(j, where));
  }
  return rows;
}

std::vector<ResultRow> ReadResults(const fs::path& dir_or_file) {
  const fs::path p = fs::is_directory(dir_or_file) ? dir_or_file / "results.jsonl" : dir_or_file;
  JR_CHECK(fs::exists(p), p.string(), ": no results file");
  return ReadResultsJsonl(p);
}

std::string FormatResultsCsv(const std::vector<ResultRow>& rows) {
  std::set<std::string> metric_names;
  for (const auto& r : rows) {
    for (auto it = r.metrics.begin(); it != r.metrics.end(); ++it) metric_names.insert(it.key());
  }
  std::ostringstream os;
  os << "id,index,sequence,overrides,seed,repeat,status,reason,wall_time_s,run_time_s,eval_time_s";
  for (const auto& m : metric_names) os << "," << CsvField(m);
  os << "\n";
  for (const auto& r : rows) {
    std::string overrides;
    for (auto it = r.overrides.begin(); it != r.overrides.end(); ++it) {
      overrides += (overrides.empty() ? "" : ";") + it.key() + "=" + it.value().dump();
    }
    os << r.id << "," << r.index << "," << CsvField(r.sequence) << "," << CsvField(overrides) << ","
       << (r.seed ? std::to_string(*r.seed) : "") << "," << r.repeat << "," << r.status << ","
       << CsvField(r.reason) << "," << Number(r.wall_time_s) << "," << Number(r.run_time_s) << ","
       << Number(r.eval_time_s);
    for (const auto& m : metric_names) {
      auto it = r.metrics.find(m);
      os << "," << (it == r.metrics.end() ? "" : CsvValue(*it));
    }
    os << "\n";
  }
  return os.str();
}

void WriteResultFiles(const fs::path& dir, std::vector<ResultRow> rows) {
  std::stable_sort(rows.begin(), rows.end(),
                   [](const ResultRow& a, const ResultRow& b) { return a.index < b.index; });
  std::string jsonl;
  for (const auto& r : rows) jsonl += r.ToJson().dump() + "\n";
  WriteFileAtomic(dir / "results.jsonl", jsonl);
  WriteFileAtomic(dir / "results.csv", FormatResultsCsv(rows));
}

ResultSink::ResultSink(fs::path dir, std::vector<ResultRow> existing)
    : dir_(std::move(dir)), rows_(std::move(existing)) {
  // Start from a clean file holding exactly the kept rows, then append.
  WriteResultFiles(dir_, rows_);
  const fs::path p = dir_ / "results.jsonl";
  fd_ = ::open(p.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  JR_CHECK(fd_ >= 0, p.string(), ": cannot open for appending: ", std::strerror(errno));
}

ResultSink::~ResultSink() {
  if (fd_ >= 0) ::close(fd_);
}

void ResultSink::Append(const ResultRow& row) {
  const std::string line = row.ToJson().dump() + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  // One write() of the whole line on an O_APPEND descriptor, then fsync: a kill can only lose the
  // row entirely, never leave half of it.
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    JR_CHECK(n > 0, (dir_ / "results.jsonl").string(), ": write failed: ", std::strerror(errno));
    done += static_cast<size_t>(n);
  }
  ::fsync(fd_);
  rows_.push_back(row);
  std::vector<ResultRow> sorted = rows_;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const ResultRow& a, const ResultRow& b) { return a.index < b.index; });
  WriteFileAtomic(dir_ / "results.csv", FormatResultsCsv(sorted));
}

void ResultSink::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  WriteResultFiles(dir_, rows_);
}

std::vector<ResultRow> ResultSink::rows() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rows_;
}

}  // namespace jr::batch
