#pragma once
// Reports (issue 8, docs/report.md): a self-contained folder with index.html and PNG images that
// shows a run (renderings of the maps fused from keyframes, keyframe overlays, charts, metrics) or
// a batch of runs (sortable table, box plots). The HTML uses relative links only, loads nothing
// from the network and carries no external script or style sheet.
//
// A report never fails because the run is incomplete: every part whose inputs are missing is
// replaced by a note saying what is missing (ReportResult::missing lists them too).
#include <filesystem>
#include <string>
#include <vector>

namespace jr::report {

struct ReportOptions {
  std::filesystem::path gt_sequence;  // SEQ with ground truth; empty: config.json's sequence is
                                      // used for images only (no ground truth, no scoring)
  bool force = false;                 // replace an existing output folder
  bool update_run_metrics = true;     // write objects[].model_* into RUN/metrics.json (with SEQ)
  int overlay_frames = 6;             // >= 0: keyframes shown with overlays
  int fuse_keyframes = 40;            // >= 1: keyframes per map fused into its point cloud
  int fuse_stride_px = 3;             // >= 1: pixel stride when fusing a keyframe
  int view_width_px = 480;            // >= 64: width of the scene renderings
  int object_view_px = 320;           // >= 64: side of the object model renderings
  std::string python = "/usr/bin/python3";  // with matplotlib, for the charts
  void Check() const;
};

struct ReportResult {
  std::filesystem::path index_html;
  std::vector<std::string> images;   // relative paths of every image the page shows
  std::vector<std::string> missing;  // what could not be shown and why
  std::vector<std::string> warnings;
  double seconds = 0.0;
};

// RUN -> DIR. Throws jr::Error only for unusable arguments (RUN not a folder, DIR exists without
// force, bad options).
ReportResult WriteRunReport(const std::filesystem::path& run_dir,
                            const std::filesystem::path& out_dir, const ReportOptions& options);

// A batch folder holds results.jsonl or results.csv (jointrecon batch).
bool IsBatchFolder(const std::filesystem::path& dir);

struct BatchReportOptions {
  std::filesystem::path baseline;  // another batch folder or results file to colour against
  std::filesystem::path bench;     // a Google Benchmark JSON file (bench_pipeline) shown as a
                                   // speed table; empty: DIR/bench_pipeline.json if present
  double tolerance = 0.05;         // >= 0: relative change that counts as better/worse
  bool force = false;
  std::string python = "/usr/bin/python3";
  void Check() const;
};

ReportResult WriteBatchReport(const std::filesystem::path& batch_dir,
                              const std::filesystem::path& out_dir,
                              const BatchReportOptions& options);

}  // namespace jr::report
