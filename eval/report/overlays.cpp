// Keyframe overlays (the paper's Figures 4B/6B): the segments assigned to each map tinted, point
// measurements coloured by map and, with ground truth, wrongly classified points crossed out.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/error.h"
#include "eval/report/common.h"
#include "eval/report/context.h"

namespace jr::report {

namespace {

cv::Scalar Bgr(int map) {
  const auto c = MapColor(map);
  return cv::Scalar(c[2], c[1], c[0]);
}

// Which ground-truth instance ids each map was paired with (metrics.json maps[]).
std::map<int, std::set<int>> ClassesOfMaps(const Json& metrics) {
  std::map<int, std::set<int>> out;
  if (!metrics.is_object() || !metrics.contains("maps")) return out;
  for (const auto& m : metrics["maps"]) {
    if (!m.value("map_id", Json()).is_number_integer()) continue;
    const int id = m["map_id"].get<int>();
    out[id];  // present, maybe paired with nothing
    if (m.contains("gt_ids") && m["gt_ids"].is_array()) {
      for (const auto& g : m["gt_ids"]) out[id].insert(g.get<int>());
    } else if (m.value("gt_id", Json()).is_number_integer()) {
      out[id].insert(m["gt_id"].get<int>());
    }
  }
  return out;
}

}  // namespace

void RenderOverlays(RunContext& ctx, std::string* html, std::vector<std::string>* images) {
  *html += "<h2 id=\"overlays\">Keyframe overlays</h2>\n";
  // Keyframes of the static map first (they cover the sequence), else frames with labels.
  std::vector<int> candidates;
  const auto kf = ctx.run.keyframes.find(0);
  if (kf != ctx.run.keyframes.end()) {
    for (const auto& p : kf->second) {
      const int f = ctx.FrameOf(p.timestamp);
      if (f >= 0) candidates.push_back(f);
    }
  }
  std::map<int, std::vector<const eval::LabelRow*>> labels_of_frame;
  if (ctx.run.labels)
    for (const auto& l : *ctx.run.labels) labels_of_frame[l.frame].push_back(&l);
  if (candidates.empty()) {
    std::set<int> s;
    for (const auto& [f, p] : ctx.run.label_images) s.insert(f);
    for (const auto& [f, v] : labels_of_frame) s.insert(f);
    candidates.assign(s.begin(), s.end());
  }
  if (candidates.empty() || ctx.options.overlay_frames == 0) {
    *html +=
        "<p class=\"missing\">No overlays: the run has no keyframes, labels.csv or "
        "labels/*.png.</p>\n";
    if (ctx.options.overlay_frames > 0) ctx.missing.push_back("overlays: no keyframes or labels");
    return;
  }
  const size_t n = candidates.size(), want = static_cast<size_t>(ctx.options.overlay_frames);
  std::vector<int> frames;
  for (size_t k = 0; k < std::min(n, want); ++k)
    frames.push_back(candidates[(n <= want || want == 1) ? k : k * (n - 1) / (want - 1)]);
  if (!ctx.seq)
    ctx.missing.push_back("overlays: no sequence images (pass --gt SEQ): drawn on grey");
  const auto classes = ClassesOfMaps(ctx.metrics);
  std::map<int, int> onset;  // instance -> onset frame
  if (ctx.metrics.is_object() && ctx.metrics.contains("objects")) {
    for (const auto& o : ctx.metrics["objects"])
      if (o.value("onset_frame", Json()).is_number_integer())
        onset[o["gt_id"].get<int>()] = o["onset_frame"].get<int>();
  }
  int static_map = 0;
  for (const auto& [m, ids] : classes)
    if (ids.count(0)) static_map = m;
  *html +=
      "<p>Segments assigned to each map tinted, point measurements as dots coloured by map "
      "(hollow grey: not assigned)";
  if (ctx.gt) *html += ", wrongly classified points crossed in red (boundary points not judged)";
  *html += ".</p>\n<div class=\"row\">\n";
  const Intrinsics* K = ctx.seq ? &ctx.seq->info().intrinsics : nullptr;
  for (int f : frames) {
    cv::Mat img;
    cv::Mat mask;
    try {
      if (ctx.seq) img = ctx.seq->Load(f).rgb;
      if (ctx.gt && K && static_cast<size_t>(f) < ctx.gt->mask_paths.size() &&
          !ctx.gt->mask_paths[static_cast<size_t>(f)].empty())
        mask = ctx.gt->LoadMask(f, *K);
    } catch (const Error& e) {
      ctx.warnings.push_back(e.what());
    }
    cv::Mat labels;
    const auto li = ctx.run.label_images.find(f);
    if (li != ctx.run.label_images.end()) {
      labels = cv::imread(li->second.string(), cv::IMREAD_UNCHANGED);
      if (labels.type() != CV_16UC1) {
        ctx.warnings.push_back(li->second.string() + ": not a 16-bit label image");
        labels.release();
      }
    }
    if (img.empty()) {
      const cv::Size sz = !labels.empty() ? labels.size() : cv::Size(640, 480);
      img = cv::Mat(sz, CV_8UC3, cv::Scalar(128, 128, 128));
    }
    if (!labels.empty() && labels.size() == img.size()) {
      cv::Mat tint = img.clone();
      for (int v = 0; v < img.rows; ++v) {
        for (int u = 0; u < img.cols; ++u) {
          const int l = labels.at<uint16_t>(v, u);
          if (l == 65535) continue;
          const cv::Scalar c = Bgr(l);
          tint.at<cv::Vec3b>(v, u) = cv::Vec3b(
              static_cast<uint8_t>(c[0]), static_cast<uint8_t>(c[1]), static_cast<uint8_t>(c[2]));
        }
      }
      cv::addWeighted(img, 0.55, tint, 0.45, 0.0, img);
    }
    const bool judge = !mask.empty() && mask.size() == img.size() && !classes.empty();
    int wrong = 0, shown = 0;
    for (const eval::LabelRow* l : labels_of_frame[f]) {
      const cv::Point p(static_cast<int>(std::lround(l->u)), static_cast<int>(std::lround(l->v)));
      if (p.x < 0 || p.y < 0 || p.x >= img.cols || p.y >= img.rows) continue;
      ++shown;
      if (l->map < 0) {
        cv::circle(img, p, 2, cv::Scalar(160, 160, 160), 1, cv::LINE_AA);
        continue;
      }
      cv::circle(img, p, 2, Bgr(l->map), cv::FILLED, cv::LINE_AA);
      if (!judge) continue;
      const int g = mask.at<uint16_t>(p.y, p.x);
      // Boundary points are not judged (as in the scorer): the mask changes within 2 px.
      bool boundary = false;
      for (int dv = -2; dv <= 2 && !boundary; ++dv)
        for (int du = -2; du <= 2 && !boundary; ++du) {
          const int x = std::clamp(p.x + du, 0, img.cols - 1),
                    y = std::clamp(p.y + dv, 0, img.rows - 1);
          boundary = mask.at<uint16_t>(y, x) != g;
        }
      if (boundary) continue;
      const auto it = classes.find(l->map);
      bool ok = it != classes.end() && it->second.count(g);
      // Before its onset an object's points may be static (no method can know yet).
      if (!ok && g > 0 && onset.count(g) && f < onset[g] && l->map == static_map) ok = true;
      if (!ok) {
        ++wrong;
        cv::drawMarker(img, p, cv::Scalar(0, 0, 255), cv::MARKER_TILTED_CROSS, 7, 1);
      }
    }
    const std::string rel = "img/overlay_" + eval::LabelImageName(f);
    images->push_back(WritePng(ctx.out, rel, img));
    std::string cap = "frame " + std::to_string(f) + ": " + std::to_string(shown) + " points";
    if (judge) cap += ", " + std::to_string(wrong) + " wrong";
    if (labels.empty()) cap += ", no label image";
    *html += "<figure><img src=\"" + rel + "\" alt=\"overlay frame " + std::to_string(f) +
             "\"><figcaption>" + HtmlEscape(cap) + "</figcaption></figure>\n";
  }
  *html += "</div>\n";
}

}  // namespace jr::report
