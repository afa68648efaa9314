#pragma once
// Scores a run folder against a sequence's ground truth (docs/run-folder.md, "Metrics"). Reads
// only files: the pipeline is never linked, so other systems' outputs are scored the same way.
#include <filesystem>
#include <functional>
#include <map>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "eval/run_folder.h"
#include "eval/trajectory.h"
#include "io/groundtruth.h"
#include "io/json.h"
#include "io/sequence.h"

namespace jr::eval {

struct EvalOptions {
  AlignmentMode alignment = AlignmentMode::kSe3;  // camera ATE alignment
  double max_dt_s = 0.02;  // s, (0, 1]: timestamp tolerance for recorded (non-synthetic) sequences
  double synthetic_dt_s =
      1e-4;                    // s, (0, max_dt_s]: synthetic sequences match by frame (same stamp)
  int rpe_delta_frames = 0;    // frames, >= 0: fixed RPE delta; 0 = rpe_delta_s converted with fps
  double rpe_delta_s = 1.0;    // s, > 0: fixed RPE delta when rpe_delta_frames is 0
  int boundary_radius_px = 2;  // px, >= 0: points this close to a mask boundary are reported apart
  int min_visible_pixels = 1000;     // px, >= 1: an object counts as detectable from this mask size
  double min_motion_m = 0.01;        // m, >= 0: motion needed before an object counts as moving ...
  double motion_sigma_factor = 3.0;  // ... or this many depth sigmas at its depth, if larger
  double min_rotation_deg = 2.0;     // deg, >= 0: ... or this rotation
  bool mask_iou = true;              // score labels/*.png against the ground-truth masks
  bool verify_checksum = true;       // compare config.json's sequence checksum with the sequence
  void Check() const;
};

// Where the evaluator gets images; the defaults read the files. Benchmarks and tests may serve
// them from memory. Both return CV_16UC1 images of the sequence's size.
struct EvalImageSource {
  std::function<cv::Mat(int frame)> gt_mask;     // ground-truth instance mask of a frame
  std::function<cv::Mat(int frame)> run_labels;  // the run's labels/<frame>.png
};

struct EvalResult {
  Json metrics = Json::object();                  // metrics.json
  std::map<std::string, std::string> side_files;  // file suffix (e.g. "camera.csv") -> CSV text
  std::vector<std::string> warnings;              // also in metrics["warnings"]
  bool scorable = false;  // false when not a single metric could be computed
};

// Throws jr::Error for contradictory inputs: a checksum mismatch, estimated poses none of whose
// timestamps match the sequence, labels on frames the sequence lacks, label images of the wrong
// size.
EvalResult Evaluate(const RunFolder& run, const Sequence& seq, const GroundTruth& gt,
                    const EvalOptions& options, const EvalImageSource& images = {});

// Writes metrics.json at `metrics_path` and each side file as <stem>.<suffix> next to it.
void WriteEvalResult(const EvalResult& result, const std::filesystem::path& metrics_path);

// A compact human-readable table of the headline numbers.
std::string FormatSummaryTable(const Json& metrics);

}  // namespace jr::eval
