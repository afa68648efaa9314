// jointrecon report RUN: assembles the run report (docs/report.md).
#include <chrono>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/strings.h"
#include "core/timer.h"
#include "eval/evaluate.h"
#include "eval/report/common.h"
#include "eval/report/context.h"
#include "eval/report/page.h"

namespace jr::report {

namespace fs = std::filesystem;

void ReportOptions::Check() const {
  JR_CHECK(overlay_frames >= 0, "report: overlay_frames must be >= 0");
  JR_CHECK(fuse_keyframes >= 1, "report: fuse_keyframes must be >= 1");
  JR_CHECK(fuse_stride_px >= 1, "report: fuse_stride_px must be >= 1");
  JR_CHECK(view_width_px >= 64 && view_width_px <= 4096,
           "report: view_width_px must be in [64, 4096]");
  JR_CHECK(object_view_px >= 64 && object_view_px <= 4096,
           "report: object_view_px must be in [64, 4096]");
}

namespace {

// Parses a side CSV (header + numeric/text cells) into columns by name.
std::map<std::string, std::vector<std::string>> CsvColumns(const std::string& text) {
  std::map<std::string, std::vector<std::string>> cols;
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> names;
  while (std::getline(in, line)) {
    if (Trim(line).empty()) continue;
    std::vector<std::string> cells = SplitCsvRecord(line);
    if (names.empty()) {
      names = cells;
      continue;
    }
    for (size_t i = 0; i < names.size(); ++i)
      cols[names[i]].push_back(i < cells.size() ? cells[i] : "");
  }
  return cols;
}

Json Num(const std::string& s) {
  double d;
  return ParseDouble(Trim(s), &d) ? Json(d) : Json(nullptr);
}

void LoadInputs(RunContext& ctx) {
  const ReportOptions& o = ctx.options;
  fs::path seq_dir = o.gt_sequence;
  if (seq_dir.empty() && ctx.run.config && ctx.run.config->contains("sequence") &&
      (*ctx.run.config)["sequence"].contains("path")) {
    const fs::path p = (*ctx.run.config)["sequence"]["path"].get<std::string>();
    if (fs::is_directory(p)) seq_dir = p;
  }
  if (!seq_dir.empty()) {
    try {
      ctx.seq = Sequence::Open(seq_dir);
      for (const auto& f : ctx.seq->frames())
        ctx.frame_of_stamp_ms[static_cast<int>(std::lround(f.timestamp * 1e4))] = f.index;
    } catch (const Error& e) {
      ctx.missing.push_back(std::string("sequence: ") + e.what());
    }
  } else {
    ctx.missing.push_back(
        "sequence: none given (--gt SEQ) and config.json names none that exists: "
        "no images, no ground truth");
  }
  if (ctx.seq && !o.gt_sequence.empty()) {
    try {
      ctx.gt = LoadGroundTruth(*ctx.seq);
    } catch (const Error& e) {
      ctx.missing.push_back(std::string("ground truth: ") + e.what());
    }
  }
  const fs::path mpath = ctx.run.dir / "metrics.json";
  if (fs::exists(mpath)) {
    try {
      ctx.metrics = LoadJsonFile(mpath);
      for (const char* side : {"camera.csv", "objects.csv", "classification.csv", "iou.csv"}) {
        const fs::path p = ctx.run.dir / (std::string("metrics.") + side);
        if (fs::exists(p)) ctx.side_files[side] = ReadFileToString(p);
      }
    } catch (const Error& e) {
      ctx.warnings.push_back(e.what());
    }
  }
  if (ctx.metrics.is_null() && ctx.gt) {
    try {
      eval::EvalOptions eo;
      const eval::EvalResult res = eval::Evaluate(ctx.run, *ctx.seq, *ctx.gt, eo);
      ctx.metrics = res.metrics;
      ctx.side_files = res.side_files;
      for (const auto& w : res.warnings) ctx.warnings.push_back(w);
    } catch (const Error& e) {
      ctx.missing.push_back(std::string("metrics: evaluation failed: ") + e.what());
    }
  }
  if (ctx.metrics.is_null())
    ctx.missing.push_back("metrics: no RUN/metrics.json (run jointrecon eval, or pass --gt SEQ)");
}

std::string MetricsTable(const RunContext& ctx) {
  const Json& m = ctx.metrics;
  if (!m.is_object()) return "<p class=\"missing\">No metrics.</p>\n";
  std::string h = "<table class=\"kv\">\n";
  auto row = [&](const std::string& k, const Json& v, int d = 4) {
    h += "<tr><th>" + HtmlEscape(k) + "</th><td>" + FormatNumber(v, d) + "</td></tr>\n";
  };
  auto get = [&](std::initializer_list<const char*> path) {
    const Json* j = &m;
    for (const char* k : path) {
      if (!j->is_object() || !j->contains(k)) return Json();
      j = &(*j)[k];
    }
    return *j;
  };
  row("camera ATE RMSE (m)", get({"camera", "ate_rmse_m"}));
  row("camera RPE trans RMSE (m)", get({"camera", "rpe_trans_rmse_m"}));
  row("camera RPE rot RMSE (deg)", get({"camera", "rpe_rot_rmse_deg"}));
  row("camera coverage", get({"camera", "coverage"}));
  row("keyframes ATE RMSE (m)", get({"camera", "keyframes_ate_rmse_m"}));
  row("lost frames", get({"camera", "lost_frames"}));
  row("classification accuracy", get({"classification", "accuracy"}));
  row("classification MCC", get({"classification", "mcc"}));
  row("runtime fps", get({"runtime", "fps"}));
  row("ms per frame (median)", get({"runtime", "ms_per_frame_median"}));
  row("peak RSS (MB)", get({"runtime", "peak_rss_mb"}));
  h += "</table>\n";
  if (m.contains("objects") && m["objects"].is_array() && !m["objects"].empty()) {
    h += "<table class=\"grid\"><tr><th>object</th><th>model</th><th>map</th><th>ATE (m)</th>"
         "<th>rot (deg)</th><th>coverage</th><th>latency (frames)</th><th>IoU</th><th>F1</th>"
         "<th>model accuracy (m)</th><th>model completeness</th></tr>\n";
    for (const auto& o : m["objects"]) {
      h += "<tr><td>" + FormatNumber(o.value("gt_id", Json())) + " " +
           HtmlEscape(o.value("name", std::string())) + "</td><td>" +
           HtmlEscape(o.value("model", std::string())) + "</td>";
      for (const char* k :
           {"map_id", "ate_rmse_m", "rot_rmse_deg", "coverage", "detection_latency_frames",
            "iou_mean", "f1", "model_accuracy_m", "model_completeness"})
        h += "<td>" + FormatNumber(o.value(k, Json())) + "</td>";
      h += "</tr>\n";
    }
    h += "</table>\n";
  }
  return h;
}

void Charts(RunContext& ctx, std::string* html, std::vector<std::string>* images) {
  ChartSet cs;
  std::vector<std::pair<std::string, std::string>> order;  // png, caption
  if (ctx.run.map_stats) {
    std::map<int, std::pair<Json, Json>> kf, lm;
    for (const auto& r : *ctx.run.map_stats) {
      auto& k = kf[r.map];
      auto& l = lm[r.map];
      if (k.first.is_null()) k.first = k.second = l.first = l.second = Json::array();
      k.first.push_back(r.frame);
      k.second.push_back(r.keyframes);
      l.first.push_back(r.frame);
      l.second.push_back(r.point_landmarks + r.plane_landmarks);
    }
    Json sk = Json::array(), sl = Json::array();
    for (const auto& [m, xy] : kf)
      sk.push_back({{"label", "map " + std::to_string(m)}, {"x", xy.first}, {"y", xy.second}});
    for (const auto& [m, xy] : lm)
      sl.push_back({{"label", "map " + std::to_string(m)}, {"x", xy.first}, {"y", xy.second}});
    cs.Line("charts/keyframes.png", "Keyframes per map", "frame", "keyframes", sk);
    cs.Line("charts/landmarks.png", "Landmarks per map (points + planes)", "frame", "landmarks",
            sl);
    order.push_back({"charts/keyframes.png", "keyframes per map against the frame (Figure 7)"});
    order.push_back({"charts/landmarks.png", "landmarks per map against the frame (Figure 7)"});
  } else {
    ctx.missing.push_back("charts: map_stats.csv missing (keyframes/landmarks per map)");
  }
  Json trans = Json::array(), rot = Json::array();
  if (ctx.side_files.count("camera.csv")) {
    auto c = CsvColumns(ctx.side_files["camera.csv"]);
    Json x = Json::array(), y = Json::array();
    for (size_t i = 0; i < c["frame"].size(); ++i) {
      x.push_back(Num(c["frame"][i]));
      y.push_back(Num(c["ate_m"][i]));
    }
    trans.push_back({{"label", "camera ATE"}, {"x", x}, {"y", y}});
  }
  if (ctx.side_files.count("objects.csv")) {
    auto c = CsvColumns(ctx.side_files["objects.csv"]);
    std::map<std::string, std::pair<Json, Json>> t, r;
    for (size_t i = 0; i < c["frame"].size(); ++i) {
      const std::string k = "object " + c["gt_id"][i];
      if (t[k].first.is_null()) t[k].first = t[k].second = r[k].first = r[k].second = Json::array();
      t[k].first.push_back(Num(c["frame"][i]));
      t[k].second.push_back(Num(c["trans_err_m"][i]));
      r[k].first.push_back(Num(c["frame"][i]));
      r[k].second.push_back(Num(c["rot_err_deg"][i]));
    }
    for (const auto& [k, xy] : t)
      trans.push_back({{"label", k}, {"x", xy.first}, {"y", xy.second}});
    for (const auto& [k, xy] : r) rot.push_back({{"label", k}, {"x", xy.first}, {"y", xy.second}});
  }
  if (!trans.empty()) {
    cs.Line("charts/pose_error_trans.png", "Translation error", "frame", "error (m)", trans);
    order.push_back(
        {"charts/pose_error_trans.png", "camera ATE and object translation error per frame"});
  } else {
    ctx.missing.push_back(
        "charts: no per-frame pose errors (metrics.camera.csv / metrics.objects.csv)");
  }
  if (!rot.empty()) {
    cs.Line("charts/pose_error_rot.png", "Object rotation error", "frame", "error (deg)", rot);
    order.push_back({"charts/pose_error_rot.png", "object rotation error per frame"});
  }
  Json cls = Json::array();
  if (ctx.side_files.count("classification.csv")) {
    auto c = CsvColumns(ctx.side_files["classification.csv"]);
    Json x = Json::array(), f1 = Json::array(), acc = Json::array();
    for (size_t i = 0; i < c["frame"].size(); ++i) {
      x.push_back(Num(c["frame"][i]));
      f1.push_back(Num(c["object_f1"][i]));
      acc.push_back(Num(c["accuracy"][i]));
    }
    cls.push_back({{"label", "object F1"}, {"x", x}, {"y", f1}});
    cls.push_back({{"label", "accuracy"}, {"x", x}, {"y", acc}});
  }
  if (ctx.side_files.count("iou.csv")) {
    auto c = CsvColumns(ctx.side_files["iou.csv"]);
    std::map<std::string, std::pair<Json, Json>> s;
    for (size_t i = 0; i < c["frame"].size(); ++i) {
      const std::string k = "IoU " + c["gt"][i];
      if (s[k].first.is_null()) s[k].first = s[k].second = Json::array();
      s[k].first.push_back(Num(c["frame"][i]));
      s[k].second.push_back(Num(c["iou"][i]));
    }
    for (const auto& [k, xy] : s) cls.push_back({{"label", k}, {"x", xy.first}, {"y", xy.second}});
  }
  if (!cls.empty()) {
    cs.Line("charts/classification.png", "Classification F1 and mask IoU", "frame", "", cls);
    order.push_back(
        {"charts/classification.png", "point classification F1/accuracy and mask IoU per frame"});
  } else {
    ctx.missing.push_back(
        "charts: no per-frame classification or IoU (metrics.classification.csv / "
        "metrics.iou.csv)");
  }
  if (ctx.run.timings && !ctx.run.timings->frame.empty()) {
    const auto& t = *ctx.run.timings;
    Json series = Json::array(), bars = Json::array();
    for (size_t s = 0; s < t.stages.size(); ++s) {
      series.push_back({{"label", t.stages[s]}, {"x", t.frame}, {"y", t.stage_ms[s]}});
      std::vector<double> v = t.stage_ms[s];
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      bars.push_back({{"label", t.stages[s]}, {"value", v[v.size() / 2]}});
    }
    series.push_back({{"label", "total"}, {"x", t.frame}, {"y", t.total_ms}});
    cs.Line("charts/runtime.png", "Runtime per stage", "frame", "ms", series);
    cs.Bar("charts/runtime_median.png", "Median runtime per stage", "ms", bars);
    order.push_back({"charts/runtime.png", "per-stage runtime per frame"});
    order.push_back({"charts/runtime_median.png", "median per-stage runtime"});
  } else {
    ctx.missing.push_back("charts: timings.csv missing (runtime)");
  }
  *html += "<h2 id=\"charts\">Charts</h2>\n";
  std::string why;
  const auto drawn = cs.Draw(ctx.out, ctx.options.python, &why);
  const std::set<std::string> ok(drawn.begin(), drawn.end());
  if (!why.empty()) {
    ctx.missing.push_back("charts: " + why);
    *html += "<p class=\"missing\">" + HtmlEscape(why) + "</p>\n";
  }
  *html += "<div class=\"row\">\n";
  for (const auto& [png, cap] : order) {
    if (!ok.count(png)) continue;
    images->push_back(png);
    *html += "<figure><img src=\"" + png + "\" alt=\"" + HtmlEscape(cap) + "\"><figcaption>" +
             HtmlEscape(cap) + "</figcaption></figure>\n";
  }
  *html += "</div>\n";
}

}  // namespace

ReportResult WriteRunReport(const fs::path& run_dir, const fs::path& out_dir,
                            const ReportOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  RunContext ctx;
  ctx.options = options;
  ctx.run = eval::LoadRunFolder(run_dir);  // throws for a folder that is no run at all
  for (const auto& w : ctx.run.warnings) ctx.warnings.push_back(w);
  // Say which parts of the contract the run lacks.
  if (!ctx.run.camera) ctx.missing.push_back("camera.txt missing: no camera trajectory");
  if (!ctx.run.frames) ctx.missing.push_back("frames.csv missing");
  if (ctx.run.keyframes.empty()) ctx.missing.push_back("keyframes/ missing: no fused maps");
  if (!ctx.run.labels) ctx.missing.push_back("labels.csv missing: no point overlays");
  if (ctx.run.label_images.empty())
    ctx.missing.push_back("labels/*.png missing: no segment overlays");
  if (!ctx.run.landmarks) ctx.missing.push_back("landmarks.csv missing");
  StagedDir staged(out_dir, options.force);
  ctx.out = staged.path();
  // Stage times go on the page (a report for a 300-frame run must stay well under 20 s).
  std::vector<std::pair<std::string, double>> stage_ms;
  Timer timer;
  auto lap = [&](const char* name) {
    stage_ms.emplace_back(name, timer.ElapsedMs());
    timer.Reset();
  };
  LoadInputs(ctx);
  lap("inputs and metrics");
  BuildClouds(ctx);
  lap("map clouds");
  AddModelQuality(ctx);
  lap("model quality");
  if (ctx.gt && ctx.metrics.is_object() && options.update_run_metrics) {
    try {
      WriteFileAtomic(ctx.run.dir / "metrics.json", DumpJson(ctx.metrics));
      for (const auto& [suffix, text] : ctx.side_files) {
        const fs::path p = ctx.run.dir / ("metrics." + suffix);
        if (!fs::exists(p)) WriteFileAtomic(p, text);
      }
    } catch (const std::exception& e) {
      ctx.warnings.push_back(std::string("cannot update RUN/metrics.json: ") + e.what());
    }
  }
  if (ctx.metrics.is_object()) WriteFileAtomic(ctx.out / "metrics.json", DumpJson(ctx.metrics));

  ReportResult res;
  std::string body;
  body += "<h2 id=\"summary\">Summary</h2>\n" + MetricsTable(ctx);
  std::string scene;
  try {
    RenderScene(ctx, &scene, &res.images);
  } catch (const Error& e) {
    ctx.missing.push_back(std::string("renderings: ") + e.what());
  }
  lap("renderings");
  body += scene;
  std::string overlays;
  RenderOverlays(ctx, &overlays, &res.images);
  lap("overlays");
  body += overlays;
  Charts(ctx, &body, &res.images);
  lap("charts");
  body += "<p class=\"foot\">Report stages (ms):";
  for (const auto& [name, ms] : stage_ms)
    body += " " + name + " " + FormatNumber(Json(ms), 4) + ";";
  body += "</p>\n";

  Page page("jointrecon report: " + run_dir.filename().string());
  std::string head = "<p>Run <code>" + HtmlEscape(fs::absolute(run_dir).string()) + "</code>";
  if (ctx.seq) head += ", sequence <code>" + HtmlEscape(ctx.seq->dir().string()) + "</code>";
  if (ctx.run.config) {
    const Json& c = *ctx.run.config;
    if (c.contains("git_commit"))
      head += ", commit <code>" + HtmlEscape(c["git_commit"].dump()) + "</code>";
    if (c.contains("seed")) head += ", seed " + HtmlEscape(c["seed"].dump());
  }
  head += ". Data: <a href=\"metrics.json\">metrics.json</a>";
  if (fs::exists(ctx.out / "charts" / "spec.json"))
    head += ", <a href=\"charts/spec.json\">chart data</a>";
  head += ".</p>\n";
  page.Add(head);
  page.Add(MissingSection(ctx.missing, ctx.warnings));
  page.Add(body);
  WriteFileAtomic(ctx.out / "index.html", page.Html());
  staged.Commit();
  res.index_html = out_dir / "index.html";
  res.missing = ctx.missing;
  res.warnings = ctx.warnings;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace jr::report
