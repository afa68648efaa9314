#pragma once
// The RGB-D sequence format (docs/sequence-format.md): TUM RGB-D layout plus sequence.json,
// masks, object trajectories and object models. This header is the pipeline's view: inputs only
// (images, intrinsics). Ground truth lives in io/groundtruth.h, which only eval and tests use.
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "io/json.h"

namespace jr {

inline constexpr const char* kSequenceFormat = "jointrecon-sequence/1";

struct ObjectInfo {
  int id = 0;                // instance id, > 0, as in the masks
  std::string name;          // instance name
  std::string model;         // model name: SEQ/models/<model>.ply; instances may share one
  int moves_from_frame = 0;  // first frame index in which it moves (information only)
};

struct SequenceInfo {
  Intrinsics intrinsics;
  double depth_scale = 5000.0;  // PNG value per metre
  double fps = 30.0;
  Json source = Json::object();  // free-form provenance (scene file, seed, renderer version)
  std::vector<ObjectInfo> objects;
  bool has_sequence_json = false;  // false for a plain recorded TUM sequence
};

struct SequenceOptions {
  Intrinsics intrinsics;        // used when there is no sequence.json (TUM fr1/2/3 default preset)
  double depth_scale = 5000.0;  // likewise
  double max_assoc_dt = 0.02;   // s, rgb/depth association tolerance
};

struct FrameEntry {
  int index = 0;
  double timestamp = 0.0;  // rgb timestamp, s
  double depth_timestamp = 0.0;
  std::string rgb_path;  // relative to the sequence folder
  std::string depth_path;
};

struct RgbdFrame {
  cv::Mat rgb;    // CV_8UC3, BGR (OpenCV order)
  cv::Mat depth;  // CV_32FC1, metres, 0 = invalid
};

class Sequence {
 public:
  // Opens a sequence folder; throws jr::Error naming the file and field on any problem.
  static Sequence Open(const std::filesystem::path& dir, const SequenceOptions& options = {});

  const std::filesystem::path& dir() const { return dir_; }
  const SequenceInfo& info() const { return info_; }
  int NumFrames() const { return static_cast<int>(frames_.size()); }
  const FrameEntry& frame(int i) const { return frames_.at(static_cast<size_t>(i)); }
  const std::vector<FrameEntry>& frames() const { return frames_; }

  // Loads frame i; throws jr::Error naming the file if an image is missing, unreadable, of the
  // wrong type or of a size that disagrees with the intrinsics.
  RgbdFrame Load(int i) const;

  // Content checksum (hex) of the inputs: sequence.json, the lists and every rgb/depth image.
  std::string Checksum() const;

 private:
  std::filesystem::path dir_;
  SequenceInfo info_;
  std::vector<FrameEntry> frames_;
};

// Image readers with the checks above (exposed for the ground-truth loader and tools).
cv::Mat ReadImageChecked(const std::filesystem::path& path, int expected_type,
                         const Intrinsics& intr);

SequenceInfo ParseSequenceJson(const Json& j, const std::string& source);
Json SequenceInfoToJson(const SequenceInfo& info);

}  // namespace jr
