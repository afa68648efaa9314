// jointrecon report BATCH_DIR: a sortable table of every run and per-metric box plots, coloured
// against a baseline batch when one is given (docs/report.md).
#include <chrono>
#include <cmath>
#include <cstdint>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/strings.h"
#include "eval/report/common.h"
#include "eval/report/page.h"
#include "eval/report/report.h"
#include "io/json.h"

namespace jr::report {

namespace fs = std::filesystem;

void BatchReportOptions::Check() const {
  JR_CHECK(tolerance >= 0, "report: tolerance must be >= 0");
}

bool IsBatchFolder(const fs::path& dir) {
  return fs::is_regular_file(dir / "results.jsonl") || fs::is_regular_file(dir / "results.csv");
}

namespace {

// Rows as flat JSON objects, from results.jsonl (preferred: typed) or results.csv.
std::vector<Json> LoadRows(const fs::path& where, std::vector<std::string>* warnings) {
  fs::path p = where;
  if (fs::is_directory(p))
    p = fs::exists(p / "results.jsonl") ? p / "results.jsonl" : p / "results.csv";
  JR_CHECK(fs::is_regular_file(p), "report: ", where.string(),
           " holds no results.jsonl or results.csv");
  const std::string text = ReadFileToString(p);
  std::vector<Json> rows;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  if (p.extension() == ".jsonl") {
    while (std::getline(in, line)) {
      ++lineno;
      if (Trim(line).empty()) continue;
      try {
        Json j = ParseJsonText(line, p.string() + ":" + std::to_string(lineno));
        if (j.is_object()) rows.push_back(std::move(j));
      } catch (const Error& e) {
        warnings->push_back(e.what());  // a torn last line must not cost the report
      }
    }
    return rows;
  }
  std::vector<std::string> names;
  while (std::getline(in, line)) {
    ++lineno;
    if (Trim(line).empty()) continue;
    std::vector<std::string> cells = SplitCsvRecord(line);  // results.csv quotes its text
    if (names.empty()) {
      names = cells;
      continue;
    }
    Json row = Json::object();
    for (size_t i = 0; i < names.size(); ++i) {
      const std::string v = i < cells.size() ? cells[i] : "";
      double d;
      if (ParseDouble(Trim(v), &d)) {
        // Whole numbers as integers, as results.jsonl has them (a seed pairs by its JSON text).
        const bool whole = std::floor(d) == d && std::fabs(d) < 9e15;
        row[names[i]] = whole ? Json(static_cast<int64_t>(d)) : Json(d);
      } else if (names[i] == "overrides" && !v.empty()) {
        // The grid point as JSON text, so that rows pair as those of results.jsonl do.
        try {
          row[names[i]] = ParseJsonText(v, p.string() + ":" + std::to_string(lineno));
        } catch (const Error& e) {
          warnings->push_back(e.what());
          row[names[i]] = v;
        }
      } else {
        row[names[i]] = v;
      }
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

// Flattens nested objects ("camera": {"ate_rmse_m": ..}) to dotted keys.
void Flatten(const Json& j, const std::string& prefix, Json* out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string k = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object() && k != "overrides") {
      Flatten(*it, k, out);
    } else {
      (*out)[k] = *it;
    }
  }
}

std::string Cell(const Json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number()) return FormatNumber(v, 5);
  return v.dump();
}

// +1 when larger is better, -1 when smaller is better, 0 unknown (not coloured).
int Direction(const std::string& key) {
  static const char* kHigher[] = {"f1",        "iou",    "accuracy", "coverage",    "mcc",
                                  "precision", "recall", "fps",      "completeness"};
  static const char* kLower[] = {"ate",           "rpe",  "rmse", "err",  "latency", "ms",
                                 "contamination", "lost", "rss",  "wall", "time",    "_m"};
  for (const char* h : kHigher)
    if (key.find(h) != std::string::npos) return +1;
  for (const char* l : kLower)
    if (key.find(l) != std::string::npos) return -1;
  return 0;
}

std::string PairKey(const Json& row) {
  std::string k;
  for (const char* f : {"sequence", "overrides", "seed"})
    k += (row.contains(f) ? row[f].dump() : "") + "|";
  return k;
}

const char* kSortScript = R"(document.querySelectorAll('table.sortable').forEach(function(t){
  t.querySelectorAll('th').forEach(function(th,i){th.classList.add('sortable');
    th.addEventListener('click',function(){
      var rows=Array.prototype.slice.call(t.tBodies[0].rows);
      var asc=th.getAttribute('data-asc')!=='1';th.setAttribute('data-asc',asc?'1':'0');
      rows.sort(function(a,b){var x=a.cells[i].getAttribute('data-v')||a.cells[i].textContent,
        y=b.cells[i].getAttribute('data-v')||b.cells[i].textContent;
        var nx=parseFloat(x),ny=parseFloat(y);
        var c=(!isNaN(nx)&&!isNaN(ny))?nx-ny:x.localeCompare(y);return asc?c:-c;});
      rows.forEach(function(r){t.tBodies[0].appendChild(r);});});});});
)";

// The end-to-end benchmark (bench/bench_pipeline.cpp, Google Benchmark JSON): one row per
// benchmark with its label, fps and every *_ms counter. A file that cannot be read is listed as
// missing, not fatal.
std::string BenchSection(const fs::path& file, std::vector<std::string>* missing) {
  Json j;
  try {
    j = LoadJsonFile(file);
    JR_CHECK(j.contains("benchmarks") && j["benchmarks"].is_array(), file.string(),
             ": no \"benchmarks\" array (not a --benchmark_out JSON file)");
  } catch (const Error& e) {
    missing->push_back(std::string("bench: ") + e.what());
    return "";
  }
  std::vector<std::string> cols;
  std::set<std::string> seen;
  for (const auto& b : j["benchmarks"]) {
    for (auto it = b.begin(); it != b.end(); ++it) {
      const std::string& k = it.key();
      const bool counter = k == "fps" || k == "cpu_ms_per_frame" || k == "rss_growth_mb" ||
                           (k.size() > 3 && k.compare(k.size() - 3, 3, "_ms") == 0);
      if (counter && it->is_number() && seen.insert(k).second) cols.push_back(k);
    }
  }
  std::string h =
      "<h2>End-to-end benchmark</h2>\n<p><code>" + HtmlEscape(file.string()) + "</code>";
  if (j.contains("context") && j["context"].is_object()) {
    const Json& c = j["context"];
    h += ": " + HtmlEscape(c.value("date", std::string())) + ", " +
         HtmlEscape(c.value("host_name", std::string())) + ", " +
         HtmlEscape(Cell(c.value("num_cpus", Json()))) + " CPUs, load " +
         HtmlEscape(Cell(c.value("load_avg", Json())));
  }
  h += ". fps is wall-clock; *_ms are milliseconds per frame.</p>\n";
  h += "<div style=\"overflow-x:auto\"><table class=\"grid sortable\"><thead><tr><th>benchmark"
       "</th>";
  for (const auto& c : cols) h += "<th>" + HtmlEscape(c) + "</th>";
  h += "</tr></thead><tbody>\n";
  for (const auto& b : j["benchmarks"]) {
    h += "<tr><td class=\"txt\">";
    h += HtmlEscape(b.value("label", b.value("name", std::string())));
    h += "</td>";
    for (const auto& c : cols) {
      const Json v = b.contains(c) ? b[c] : Json();
      h += "<td";
      if (v.is_number()) {
        h += " data-v=\"";
        h += v.dump();
        h += '"';
      }
      h += '>';
      h += HtmlEscape(v.is_number() ? FormatNumber(v, 4) : Cell(v));
      h += "</td>";
    }
    h += "</tr>\n";
  }
  h += "</tbody></table></div>\n";
  return h;
}

}  // namespace

ReportResult WriteBatchReport(const fs::path& batch_dir, const fs::path& out_dir,
                              const BatchReportOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  ReportResult res;
  std::vector<Json> raw = LoadRows(batch_dir, &res.warnings);
  std::vector<Json> rows;
  for (const auto& r : raw) {
    Json f = Json::object();
    Flatten(r, "", &f);
    rows.push_back(std::move(f));
  }
  std::map<std::string, Json> base;
  if (!options.baseline.empty()) {
    try {
      for (const auto& r : LoadRows(options.baseline, &res.warnings)) {
        Json f = Json::object();
        Flatten(r, "", &f);
        base[PairKey(f)] = f;
      }
    } catch (const Error& e) {
      res.missing.push_back(std::string("baseline: ") + e.what());
    }
  }
  // Columns in order of first appearance; numeric ones are metrics.
  std::vector<std::string> cols;
  std::set<std::string> seen, numeric;
  for (const auto& r : rows) {
    for (auto it = r.begin(); it != r.end(); ++it) {
      if (seen.insert(it.key()).second) cols.push_back(it.key());
      if (it->is_number() && !it->is_boolean()) numeric.insert(it.key());
    }
  }
  for (const char* not_metric : {"seed", "repeat", "index"}) numeric.erase(not_metric);
  StagedDir staged(out_dir, options.force);
  const fs::path out = staged.path();
  Page page("jointrecon batch report: " + batch_dir.filename().string());
  std::string h = "<p>Batch <code>" + HtmlEscape(fs::absolute(batch_dir).string()) +
                  "</code>: " + std::to_string(rows.size()) + " runs";
  if (!base.empty())
    h += "; colours against baseline <code>" + HtmlEscape(options.baseline.string()) +
         "</code> (green better, red worse by more than " +
         FormatNumber(Json(100 * options.tolerance), 3) +
         " %; hover a cell for the baseline value)";
  h += ". Click a column header to sort.</p>\n";
  if (rows.empty()) res.missing.push_back("results: no rows");
  h += "<div style=\"overflow-x:auto\"><table class=\"grid sortable\"><thead><tr>";
  for (const auto& c : cols) h += "<th>" + HtmlEscape(c) + "</th>";
  h += "</tr></thead><tbody>\n";
  for (const auto& r : rows) {
    h += "<tr>";
    const auto b = base.find(PairKey(r));
    for (const auto& c : cols) {
      const Json v = r.contains(c) ? r[c] : Json();
      std::string cls = numeric.count(c) ? "" : "txt", title;
      if (b != base.end() && numeric.count(c) && v.is_number() && b->second.contains(c) &&
          b->second[c].is_number()) {
        const double x = v.get<double>(), y = b->second[c].get<double>();
        const int dir = Direction(c);
        const double rel = (x - y) / std::max(std::abs(y), 1e-12);
        if (dir != 0 && std::abs(rel) > options.tolerance && std::abs(x - y) > 1e-12)
          cls = (rel * dir > 0) ? "better" : "worse";
        title = "baseline " + FormatNumber(b->second[c], 5);
      }
      h += "<td";
      if (!cls.empty()) h += " class=\"" + cls + "\"";
      if (!title.empty()) h += " title=\"" + HtmlEscape(title) + "\"";
      if (v.is_number()) {
        h += " data-v=\"";
        h += v.dump();
        h += '"';
      }
      h += '>';  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "x" + string
      h += HtmlEscape(Cell(v));
      h += "</td>";
    }
    h += "</tr>\n";
  }
  h += "</tbody></table></div>\n";
  // Box plots per metric, grouped by sequence when the rows name one.
  ChartSet cs;
  std::vector<std::pair<std::string, std::string>> order;
  int k = 0;
  for (const auto& c : cols) {
    if (!numeric.count(c) || k >= 40) continue;
    std::map<std::string, Json> groups;
    for (const auto& r : rows) {
      if (!r.contains(c) || !r[c].is_number()) continue;
      const std::string g = r.contains("sequence") ? Cell(r["sequence"]) : "all runs";
      if (groups[g].is_null()) groups[g] = Json::array();
      groups[g].push_back(r[c]);
    }
    Json gj = Json::array();
    for (const auto& [g, v] : groups) gj.push_back({{"label", g}, {"values", v}});
    if (gj.empty()) continue;
    const std::string png = "charts/box_" + std::to_string(k++) + ".png";
    cs.Box(png, c, c, gj);
    order.push_back({png, c});
  }
  std::string why;
  const auto drawn = cs.Draw(out, options.python, &why);
  const std::set<std::string> ok(drawn.begin(), drawn.end());
  h += "<h2>Metrics across runs</h2>\n";
  if (!why.empty()) {
    res.missing.push_back("charts: " + why);
    h += "<p class=\"missing\">" + HtmlEscape(why) + "</p>\n";
  }
  for (const auto& [png, cap] : order) {
    if (!ok.count(png)) continue;
    res.images.push_back(png);
    h += "<figure><img src=\"" + png + "\" alt=\"" + HtmlEscape(cap) + "\"><figcaption>" +
         HtmlEscape(cap) + "</figcaption></figure>\n";
  }
  const fs::path bench = !options.bench.empty() ? options.bench : batch_dir / "bench_pipeline.json";
  if (!options.bench.empty() || fs::exists(bench)) h += BenchSection(bench, &res.missing);
  page.Add(MissingSection(res.missing, res.warnings));
  page.Add(h);
  page.AddScript(kSortScript);
  WriteFileAtomic(out / "index.html", page.Html());
  staged.Commit();
  res.index_html = out_dir / "index.html";
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace jr::report
