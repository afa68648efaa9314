// jointrecon inspect: runs the front end on one frame and writes what it saw (docs/frontend.md,
// "Inspect output"): features.json (points, planes, segments, timings) and overlay.png (segments
// coloured over the image, 3D points as filled dots, 2D points as rings).
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "cli/args.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/rng.h"
#include "frontend/frontend.h"
#include "io/image.h"
#include "io/json.h"
#include "io/sequence.h"
#include "pipeline/config.h"

namespace jr::cli {
namespace {

Json Vec(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json FeaturesToJson(const FrontendResult& r, int frame, const std::string& seq) {
  const FrameFeatures& f = r.features;
  Json j;
  j["format"] = "jointrecon-features/1";
  j["sequence"] = seq;
  j["frame"] = frame;
  Json points = Json::array();
  for (const PointMeasurement& p : f.points) {
    Json q;
    q["uv"] = Json::array({p.uv.x(), p.uv.y()});
    q["has_depth"] = p.has_depth;
    if (p.has_depth) {
      q["p_in_camera"] = Vec(p.p_in_camera);
      q["sigma_z"] = p.sigma_z;
    }
    q["segment"] = p.segment;
    q["size"] = p.size;
    q["angle"] = p.angle;
    q["response"] = p.response;
    points.push_back(q);
  }
  j["points"] = points;
  Json planes = Json::array();
  for (const PlaneMeasurement& p : f.planes) {
    planes.push_back({{"normal", Vec(p.normal)},
                      {"d", p.d},
                      {"centroid", Vec(p.centroid)},
                      {"pixel_count", p.pixel_count},
                      {"mse", p.mse},
                      {"segment", p.segment}});
  }
  j["planes"] = planes;
  Json segments = Json::array();
  for (const Segment& s : f.segments) {
    segments.push_back({{"kind", s.kind == Segment::Kind::kPlane ? "plane" : "depth"},
                        {"plane", s.plane},
                        {"points", s.points},
                        {"pixel_count", s.pixel_count},
                        {"has_vlad", !s.vlad.empty()}});
  }
  j["segments"] = segments;
  const FrontendTimings& t = r.timings;
  j["timings_ms"] = {{"points", t.points_ms},
                     {"planes_init", t.planes_init_ms},
                     {"planes_merge", t.planes_merge_ms},
                     {"planes_refine", t.planes_refine_ms},
                     {"depth_segments", t.depth_segments_ms},
                     {"segments", t.segments_ms},
                     {"vlad", t.vlad_ms},
                     {"total", t.total_ms}};
  int n3 = 0;
  for (const auto& p : f.points) n3 += p.has_depth;
  j["counts"] = {{"points", f.points.size()},
                 {"points_3d", n3},
                 {"planes", f.planes.size()},
                 {"segments", f.segments.size()}};
  return j;
}

cv::Mat Overlay(const cv::Mat& bgr, const FrameFeatures& f) {
  cv::Mat out =
      bgr.empty() ? cv::Mat(f.segment_labels.size(), CV_8UC3, cv::Scalar::all(0)) : bgr.clone();
  if (!f.segment_labels.empty()) {
    std::vector<cv::Vec3b> colours;
    Rng rng(7);
    for (size_t s = 0; s < f.segments.size(); ++s) {
      colours.emplace_back(static_cast<uchar>(rng.Uniform(40, 255)),
                           static_cast<uchar>(rng.Uniform(40, 255)),
                           static_cast<uchar>(rng.Uniform(40, 255)));
    }
    for (int v = 0; v < out.rows; ++v) {
      for (int u = 0; u < out.cols; ++u) {
        const int s = f.segment_labels.at<int>(v, u);
        cv::Vec3b& px = out.at<cv::Vec3b>(v, u);
        if (s < 0) {
          px = px / 2;  // dim what no segment holds
          continue;
        }
        const cv::Vec3b c = colours[static_cast<size_t>(s)];
        for (int ch = 0; ch < 3; ++ch) px[ch] = static_cast<uchar>((px[ch] + 2 * c[ch]) / 3);
        // Segment boundaries in black.
        const bool edge = (u + 1 < out.cols && f.segment_labels.at<int>(v, u + 1) != s) ||
                          (v + 1 < out.rows && f.segment_labels.at<int>(v + 1, u) != s);
        if (edge) px = cv::Vec3b(0, 0, 0);
      }
    }
  }
  for (const PointMeasurement& p : f.points) {
    const cv::Point c(static_cast<int>(std::lround(p.uv.x())),
                      static_cast<int>(std::lround(p.uv.y())));
    if (p.has_depth) {
      cv::circle(out, c, 2, p.segment >= 0 ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 255, 255),
                 cv::FILLED);
    } else {
      cv::circle(out, c, 3, cv::Scalar(0, 0, 255), 1);
    }
  }
  return out;
}

}  // namespace

const char* CmdInspectSummary() { return "run the front end on one frame and write what it saw"; }

int CmdInspect(int argc, char** argv) {
  ArgParser p(
      "inspect", "SEQ --frame K --out DIR [--vocab FILE] [--force]",
      "Runs the frame front end (SIFT points, AHC planes, depth segments, VLAD) on one frame\n"
      "and writes DIR/features.json, DIR/overlay.png (segments coloured, 3D points green\n"
      "(yellow: outside every segment), 2D points as red rings) and DIR/segments.png\n"
      "(16-bit segment index + 1 per pixel, 0 = none).");
  p.Positional("SEQ", "sequence folder");
  p.Option("frame", "K", "frame index (default 0)");
  p.Option("out", "DIR", "output folder (must not exist unless --force)");
  p.Option("vocab", "FILE", "VLAD vocabulary (default: none, no VLAD descriptors)");
  p.Option("threads", "N", "front-end threads (default 1)");
  p.Flag("fast", "fast SIFT preset (points.upsample = false)");
  p.Option("set", "k=v", "override a front-end option, e.g. frontend.planes.refine=false", true);
  p.Flag("force", "replace the output folder if it exists");
  if (!p.Parse(argc, argv)) return 0;
  const auto out = p.Get("out");
  if (!out) throw UsageError("--out DIR is required");
  const Sequence seq = Sequence::Open(p.positionals()[0]);
  const long long frame = p.GetInt("frame", 0);
  if (frame < 0 || frame >= seq.NumFrames()) {
    throw UsageError("--frame " + std::to_string(frame) + " is out of range (the sequence has " +
                     std::to_string(seq.NumFrames()) + " frames)");
  }
  FrontendOptions options = ResolveFrontendOptions(p.GetAll("set"), p.Has("fast"));
  options.num_threads = static_cast<int>(p.GetInt("threads", 1));
  options.Check();
  Vocabulary vocab;
  const bool has_vocab = p.Has("vocab");
  if (has_vocab) vocab = LoadVocabulary(*p.Get("vocab"));

  const RgbdFrame f = seq.Load(static_cast<int>(frame));
  const FrontendResult r = ExtractFrameFeatures(f.rgb, f.depth, seq.info().intrinsics, options,
                                                has_vocab ? &vocab : nullptr);
  StagedDir dir(*out, p.Has("force"));
  WriteFileAtomic(dir.path() / "features.json",
                  DumpJson(FeaturesToJson(r, static_cast<int>(frame), seq.dir().string())));
  const cv::Mat overlay = Overlay(f.rgb, r.features);
  WriteImage(dir.path() / "overlay.png", overlay);
  if (!r.features.segment_labels.empty()) {
    cv::Mat seg16;
    r.features.segment_labels.convertTo(seg16, CV_16U, 1.0, 1.0);
    WriteImage(dir.path() / "segments.png", seg16);
  }
  dir.Commit();
  int n3 = 0;
  for (const auto& pt : r.features.points) n3 += pt.has_depth;
  std::printf("frame %lld: %zu points (%d 3D), %zu planes, %zu segments, %.1f ms -> %s\n", frame,
              r.features.points.size(), n3, r.features.planes.size(), r.features.segments.size(),
              r.timings.total_ms, dir.final_path().c_str());
  return 0;
}

}  // namespace jr::cli
