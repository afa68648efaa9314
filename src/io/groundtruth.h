#pragma once
// Ground truth of a sequence (docs/sequence-format.md). Only the scoring layer (eval/) and tests
// include this header; the pipeline never reads ground truth.
#include <filesystem>
#include <map>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "geometry/rigid3.h"
#include "io/sequence.h"
#include "io/tum.h"

namespace jr {

struct GroundTruth {
  // Per frame index; nullopt where the ground truth has no pose for that frame's timestamp.
  std::vector<std::optional<Rigid3>> world_from_camera;
  // Per object instance id, per frame index.
  std::map<int, std::vector<std::optional<Rigid3>>> world_from_object;
  // Per frame index, relative mask path ("" where there is none).
  std::vector<std::string> mask_paths;
  std::filesystem::path dir;

  bool HasMasks() const;
  // 16-bit instance id per pixel; throws jr::Error naming the file when missing or malformed.
  cv::Mat LoadMask(int frame, const Intrinsics& intr) const;
  std::filesystem::path ModelPath(const std::string& model) const {
    return dir / "models" / (model + ".ply");
  }
};

// Loads whatever ground truth the sequence has (groundtruth.txt, mask.txt, objects/<id>.txt).
// Timestamps are matched exactly, else interpolated (TUM ground truth at 100 Hz) across gaps of at
// most max_gap seconds.
GroundTruth LoadGroundTruth(const Sequence& seq, double max_gap = 0.1);

// Writes a sequence folder (images, lists, ground truth, sequence.json). Used by the renderer and
// by tests; write into a StagedDir so that a failure leaves nothing half-written.
class SequenceWriter {
 public:
  SequenceWriter(const std::filesystem::path& dir, SequenceInfo info);
  // bgr: CV_8UC3; depth16: CV_16UC1 in depth_scale units; mask16: CV_16UC1 or empty.
  void AddFrame(double timestamp, const cv::Mat& bgr, const cv::Mat& depth16, const cv::Mat& mask16,
                const Rigid3& world_from_camera, const std::map<int, Rigid3>& world_from_object);
  // Writes lists, trajectories and sequence.json. Call once, after the last frame.
  void Finish();
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  SequenceInfo info_;
  int n_ = 0;
  std::vector<TumListEntry> rgb_, depth_, mask_;
  std::vector<StampedPose> cam_;
  std::map<int, std::vector<StampedPose>> obj_;
};

}  // namespace jr
