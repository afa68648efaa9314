#pragma once
// What the parts of a run report share: the run folder, the sequence (for images and ground
// truth, when available), the metrics and the per-map point clouds fused from keyframes.
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "eval/report/report.h"
#include "eval/run_folder.h"
#include "geometry/rigid3.h"
#include "io/groundtruth.h"
#include "io/json.h"
#include "io/sequence.h"

namespace jr::report {

struct MapCloud {
  std::vector<Eigen::Vector3f> p_in_map;    // in the map's own frame
  std::vector<std::array<uint8_t, 3>> rgb;  // image colours (or the map colour)
  std::string source;                       // where the points come from, for the page
};

struct RunContext {
  eval::RunFolder run;
  ReportOptions options;
  std::filesystem::path out;
  std::optional<Sequence> seq;    // images (from --gt or config.json's sequence path)
  std::optional<GroundTruth> gt;  // only with --gt
  Json metrics;                   // metrics.json (null when there is none)
  std::map<std::string, std::string> side_files;  // "camera.csv" -> CSV text
  std::map<int, MapCloud> clouds;                 // per map id
  std::map<int, int> frame_of_stamp_ms;           // round(timestamp * 1e4) -> frame index
  std::vector<std::string> missing, warnings;

  // Frame index of a timestamp of the run (sequence's frames; -1 when unknown).
  int FrameOf(double timestamp) const;
  std::vector<int> MapIds() const { return run.MapIds(); }
  // world_from_camera by frame (camera.txt).
  std::map<int, Rigid3> CameraPoses() const;
  // camera_from_objectmap by frame (objects/<map>.txt).
  std::map<int, Rigid3> ObjectPoses(int map) const;
  // world_from_objectmap at the first frame both camera.txt and objects/<map>.txt have a pose.
  std::optional<Rigid3> InitialWorldFromMap(int map) const;
  // Ground-truth instance the metrics paired with the map, its model name.
  std::optional<std::pair<int, std::string>> InstanceOfMap(int map) const;
  // objectmap_from_object fixed at the map's first frame (docs/run-folder.md); needs --gt.
  std::optional<Rigid3> MapFromObject(int map, int instance) const;
};

// Fills ctx.clouds: RUN/maps/<map>_dense.ply, else keyframes fused with the sequence's depth and
// RUN/labels/*.png, else RUN/maps/<map>.ply (landmarks).
void BuildClouds(RunContext& ctx);

// Renderings of section "Maps" (OSMesa). Appends HTML to *html and images to *images.
void RenderScene(RunContext& ctx, std::string* html, std::vector<std::string>* images);

// objects[].model_accuracy_m / model_completeness into ctx.metrics (needs --gt and models).
void AddModelQuality(RunContext& ctx);

// Keyframe overlays (OpenCV).
void RenderOverlays(RunContext& ctx, std::string* html, std::vector<std::string>* images);

}  // namespace jr::report
