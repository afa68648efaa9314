#pragma once
// Readers for every file of a run folder (docs/run-folder.md is the contract). Every file except
// the folder itself is optional: a missing file leaves its field empty (std::nullopt or an empty
// map) and the metrics that need it become null with a warning. A malformed file is an error
// naming the file, line and column.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "io/json.h"
#include "io/tum.h"

namespace jr::eval {

enum class FrameStatus { kOk, kLost, kSkipped };

struct FrameRow {
  int frame = 0;
  double timestamp = 0.0;  // s
  FrameStatus status = FrameStatus::kOk;
  std::string reason;
};

// One point measurement of labels.csv; kept compact (a run has millions of them).
struct LabelRow {
  int frame = 0;
  float u = 0.f, v = 0.f;  // px, pixel-centre convention
  float depth_m = 0.f;     // 0 for 2D points
  int segment = -1;
  int map = -1;            // 0 static, k object map k, -1 not assigned
  bool is_3d = false;      // kind point3d (else point2d)
  double timestamp = 0.0;  // s
};

struct MapStatsRow {
  int frame = 0, map = 0, keyframes = 0, point_landmarks = 0, plane_landmarks = 0;
};

struct LandmarkRow {
  int map = 0;
  long long landmark = 0;
  bool is_plane = false;  // kind plane (else point)
  int first_frame = 0;
  double u = 0.0, v = 0.0;  // px in first_frame
};

struct Timings {
  std::vector<std::string> stages;            // column names between frame and total
  std::vector<int> frame;                     // per row
  std::vector<std::vector<double>> stage_ms;  // [stage][row]
  std::vector<double> total_ms;               // per row
};

struct RunFolder {
  std::filesystem::path dir;
  std::optional<Json> config;                         // config.json
  std::optional<Json> runtime;                        // runtime.json (peak memory, wall time)
  std::optional<std::vector<FrameRow>> frames;        // frames.csv
  std::optional<std::vector<StampedPose>> camera;     // camera.txt: world_from_camera
  std::map<int, std::vector<StampedPose>> keyframes;  // keyframes/<map>.txt: map_from_camera
  std::map<int, std::vector<StampedPose>> objects;    // objects/<map>.txt: camera_from_objectmap
  // objects_history/<map>.txt: camera_from_objectmap before the map's detection (optional)
  std::map<int, std::vector<StampedPose>> object_histories;
  std::optional<std::vector<LabelRow>> labels;        // labels.csv
  std::map<int, std::filesystem::path> label_images;  // labels/<frame>.png by frame index
  std::optional<std::vector<MapStatsRow>> map_stats;  // map_stats.csv
  std::optional<Timings> timings;                     // timings.csv
  std::optional<std::vector<LandmarkRow>> landmarks;  // landmarks.csv
  std::vector<std::string> warnings;                  // e.g. unrecognised files

  // Every map id the run mentions anywhere (map 0 whenever camera.txt exists).
  std::vector<int> MapIds() const;
};

// Throws jr::Error if dir is not a folder or holds none of camera.txt, objects/, labels.csv,
// labels/ (nothing a run folder could be scored on).
RunFolder LoadRunFolder(const std::filesystem::path& dir);

// Parsers of the individual files (text + source name for messages), exposed for tests.
std::vector<FrameRow> ParseFramesCsv(const std::string& text, const std::string& source);
std::vector<LabelRow> ParseLabelsCsv(const std::string& text, const std::string& source);
std::vector<MapStatsRow> ParseMapStatsCsv(const std::string& text, const std::string& source);
Timings ParseTimingsCsv(const std::string& text, const std::string& source);
std::vector<LandmarkRow> ParseLandmarksCsv(const std::string& text, const std::string& source);

// The header line each CSV file must start with (timings.csv: "frame,<stages...>,total").
inline constexpr const char* kFramesHeader = "frame,timestamp,status,reason";
inline constexpr const char* kLabelsHeader = "frame,timestamp,kind,u,v,depth_m,segment,map";
inline constexpr const char* kMapStatsHeader =
    "frame,map,keyframes,point_landmarks,plane_landmarks";
inline constexpr const char* kLandmarksHeader = "map,landmark,kind,first_frame,u,v";

// labels/<frame>.png file name for a frame index: six digits, zero padded.
std::string LabelImageName(int frame);

}  // namespace jr::eval
