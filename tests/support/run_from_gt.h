#pragma once
// Test fixtures for the scoring layer and anything that needs a run folder: a small synthetic
// sequence written with jr::SequenceWriter, and a run folder written from a sequence's ground
// truth itself (docs/run-folder.md), which `jointrecon eval` must score as perfect.
#include <filesystem>
#include <string>

namespace jr::test {

struct TestSequenceOptions {
  int frames = 12;                // >= 2
  int width = 160, height = 120;  // px
  int moves_from_frame = 4;       // the object (instance 1) is still before this frame
  double step_m = 0.02;           // m per frame of object motion once it moves (along camera x)
  bool second_instance = false;   // adds instance 2 of the same model, never moving
  double fps = 30.0;
  double t0 = 100.0;  // s, first timestamp
};

// Writes a sequence folder: grey background at 2 m, a 40x40 px square object at 1 m that moves
// 2 px per frame in the image from moves_from_frame on, camera translating along x.
void MakeTestSequence(const std::filesystem::path& dir, const TestSequenceOptions& options = {});

struct RunFromGtOptions {
  int grid_step_px = 5;    // labelled points on a regular grid with this spacing
  int keyframe_every = 3;  // keyframes/<map>.txt holds every n-th localised frame
  // Like an ideal online method: an object's map starts at its ground-truth onset
  // (moves_from_frame); before that its points are labelled static. false: from its first frame.
  bool object_map_from_onset = true;
  bool write_label_images = true;
  bool write_landmarks = true;
};

// Writes RUN from SEQ's ground truth: config.json (with the sequence checksum), frames.csv,
// camera.txt, keyframes/, objects/ (one map per object model, numbered from 1 in the order of
// sequence.json), labels.csv, labels/*.png, map_stats.csv, timings.csv, landmarks.csv.
void WriteRunFromGroundTruth(const std::filesystem::path& seq_dir,
                             const std::filesystem::path& run_dir,
                             const RunFromGtOptions& options = {});

}  // namespace jr::test
