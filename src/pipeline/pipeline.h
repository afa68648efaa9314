#pragma once
// The per-frame orchestration of the joint reconstruction (paper, Figure 2 and Algorithm 1):
//   1. front end (points, planes, segments, VLAD);
//   2. frame-based registration of the frame to every map (static: its last N keyframes);
//   3. segment-based registration to every object map over all its keyframes (this is also
//      the relocalisation of a lost object map), fused with the frame-based result
//      (segment-based pose first, inliers fused with segment priority);
//   4. classification, Algorithm 1 generalised to several object maps;
//   5. moving-object detection on the measurements no object map claimed: segments whose
//      static-matched points are mostly static outliers start new object maps (split by motion
//      consistency, static landmarks of the object moved out of the static map);
//   6. map update of every map whose registration succeeded, bundle adjustment per map.
// No ground truth is read here. Map 0 is the static map (the dominant motion of the first
// frame), k >= 1 object maps.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <unordered_set>
#include <vector>

#include "frontend/vlad.h"
#include "geometry/camera.h"
#include "mapping/bundle_adjustment.h"
#include "mapping/map.h"
#include "pipeline/options.h"

namespace jr {

struct LabelRow {
  bool has_depth = false;
  double u = 0.0, v = 0.0, depth_m = 0.0;
  int segment = -1;
  int map = -1;  // 0 static, k object map, -1 none
};

struct FrameOutput {
  int frame = -1;
  double timestamp = 0.0;
  std::string status = "ok";  // ok | lost | skipped (docs/run-folder.md)
  std::string reason;
  std::optional<Rigid3> world_from_camera;                 // static map, online estimate
  std::map<MapId, Rigid3> camera_from_objectmap;           // object maps localised in this frame
  std::vector<LabelRow> labels;                            // one per point measurement
  cv::Mat label_image;                                     // CV_16UC1, empty when not processed
  std::map<MapId, MapStats> stats;                         // every map after this frame
  std::vector<std::pair<std::string, double>> timings_ms;  // per stage, in order
  std::vector<std::string> events;  // map creation, relocalisation, BA merges
};

// Where an object map's object stood before it was detected (beyond the paper): its landmarks
// were static-map landmarks from first_frame on, so until created_frame the object stood still
// at static_from_objectmap in the static map. camera_from_objectmap of a frame j in between is
// inverse(world_from_camera(j)) * static_from_objectmap. Known only for maps started from a
// detected motion whose static landmarks it took over.
struct ObjectHistory {
  MapId map = -1;
  int first_frame = -1;    // first frame of the static landmarks the object took over
  int created_frame = -1;  // the map exists from here on (online poses)
  Rigid3 static_from_objectmap;
  // The last frame in which it still stood there (<= created_frame - 1): between this and
  // created_frame it moved and the detection waited for evidence (detection latency), so its
  // poses there are not known.
  int last_still_frame = -1;
  // detection.refit_history: static_from_objectmap refitted at the end of the run to the static
  // landmarks at the object's old place (history_points of them, refit_inliers fitting); else,
  // or when too few fit, the motion found at the detection.
  bool refitted = false;
  int history_points = 0, refit_inliers = 0;
  // The detection's outliers that shared the motion (evidence), and how many of them the refit
  // fits (0 when it had too few inliers): a refit with enough inliers that fits no more than half
  // of 3 or more is rejected (refit_rejected; a repeated texture or a symmetric object) and the
  // detection's motion kept.
  int evidence = 0, evidence_fitting = 0;
  bool refit_rejected = false;
};

// A frame's images as ProcessFrame takes them (bgr CV_8UC3, depth CV_32F metres). A loader may
// throw jr::Error (an unreadable frame).
struct FrameImages {
  cv::Mat bgr, depth;
};
using FrameLoader = std::function<FrameImages()>;

class Pipeline {
 public:
  // vocab may be null (no VLAD: segment-based registration finds nothing). init_object_mask:
  // CV_8U or CV_16U, non-zero = object, seeds object map 1 on the first processed frame.
  Pipeline(const PipelineOptions& options, const Intrinsics& camera, const Vocabulary* vocab,
           uint64_t seed, cv::Mat init_object_mask = cv::Mat());
  ~Pipeline();

  FrameOutput ProcessFrame(int frame, double timestamp, const cv::Mat& bgr, const cv::Mat& depth);
  // The same with the images from `load`, and with `next` (the loader of frame `next_frame`) and
  // options.overlap_frontend on: right after this frame's front end, frame `next_frame` is loaded
  // and its front end run on a worker thread while this frame is registered and mapped; the call
  // for `next_frame` then takes that result instead of calling its own `load` (any other frame
  // drops it). Outputs are the same as frame by frame; an error of the next frame's load or front
  // end (unreadable, wrong size) is thrown by the call for that frame. `next` must stay callable
  // from another thread until that call (or Finish) returns.
  FrameOutput ProcessFrame(int frame, double timestamp, const FrameLoader& load, int next_frame,
                           FrameLoader next);
  // A frame that could not be read: recorded as lost with the reason, maps untouched.
  FrameOutput SkipFrame(int frame, double timestamp, const std::string& reason);
  // Waits for asynchronous bundle adjustment, merges it, and runs a final adjustment of every
  // map (sync and async modes). Returns log lines.
  std::vector<std::string> Finish();

  const std::vector<Map>& maps() const { return maps_; }
  std::vector<ObjectHistory> ObjectHistories() const;

  // Stage names, in the order of FrameOutput::timings_ms (timings.csv columns).
  static const std::vector<std::string>& StageNames();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<Map> maps_;
};

// Algorithm 1 generalised to several object maps, on registration results alone (exposed for
// tests). For each object map: whether it localised, its inliers (fused), its matched frame
// segments, and its inlier count (ties: more inliers wins).
struct ObjectClaims {
  MapId map = -1;
  bool success = false;
  int num_inliers = 0;
  std::vector<int> matched_segments;
  std::vector<int> point_inliers;  // frame point indices
  std::vector<int> plane_inliers;  // frame plane indices
};
struct Classification {
  std::vector<int> point_map;  // per frame point: 0 static, k object, -1 none
  std::vector<int> plane_map;  // per frame plane
};
// static_ok: the static registration succeeded (else unclaimed measurements get -1).
Classification ClassifyMeasurements(const FrameFeatures& frame, bool static_ok,
                                    const std::vector<ObjectClaims>& objects);

// Beyond the paper, after Algorithm 1: `segment` holds both static inliers (`static_inlier`,
// frame point indices) and inliers of object map `map` (`object_inlier`): an object touching
// static surface without a depth jump, e.g. a can passing behind a static can. Nothing happens
// when fewer than `min_claims` of the segment's points are inliers of `map` claimed by it.
// Otherwise the segment's points labelled static (0) or `map` (through a matched segment), other
// than `map`'s inliers, are decided one by one. `object_points` are the object's landmarks and
// `inlier_points` the positions of its inliers in this frame, both in the camera frame; "clear"
// static inliers are those with no object landmark within `radius`.
//   - a clear static inlier is static; any other static inlier keeps its label (a standing
//     object is an inlier of both, and its landmarks lie where its points are);
//   - a 3D point labelled `map` stays unless a clear static inlier is nearer than every inlier
//     point;
//   - a 3D point labelled static goes to `map` when an inlier point lies within `radius` and
//     nearer than every clear static inlier;
//   - 2D points and other maps' points are left alone.
// Points are judged by this frame's inliers, not by the landmarks: a landmark a mistake put on
// the static surface would otherwise pull in more of it every frame.
void SplitMixedSegment(const FrameFeatures& frame, const Segment& segment, int map,
                       const std::unordered_set<int>& static_inlier,
                       const std::unordered_set<int>& object_inlier,
                       const std::vector<Eigen::Vector3d>& object_points,
                       const std::vector<Eigen::Vector3d>& inlier_points, double radius,
                       int min_claims, Classification* cls);

// Beyond the paper (a), for planes: the static plane landmarks of a moving object's planes,
// which leave the static map with it. Two routes:
//   - a plane of a moving (member) segment that is a static inlier (`plane_inliers`) of a
//     landmark: a face the motion left in its plane (a box that slid keeps its top). It goes when
//     that landmark is the plane of a static keyframe segment holding at least
//     d.min_plane_evidence of the object's matched static point landmarks;
//   - with `static_from_camera_before` (where the object stood before it moved), any of its
//     planes (`group_planes`) matched (MatchPlanes with `inlier`) to a landmark of `local_planes`
//     at that place: its face as the static map saw it. It goes when a static keyframe saw that
//     landmark with its centroid within d.plane_centroid_distance_m of the face's centroid
//     carried there, and no plane labelled static (`plane_map` 0) is a static inlier of it (a
//     flat object lying on a table matches the table's plane there).
// Sorted, unique.
struct ObjectPlaneEvidence {
  std::vector<int> member_planes;                     // frame plane indices
  std::vector<int> group_planes;                      // frame plane indices
  std::set<LandmarkId> matched_points;                // static point landmark ids
  const Rigid3* static_from_camera_before = nullptr;  // optional
};
std::vector<LandmarkId> ObjectPlaneLandmarks(const FrameFeatures& frame, const Map& static_map,
                                             const std::vector<PlaneLandmark>& local_planes,
                                             const std::vector<MeasurementLandmark>& plane_inliers,
                                             const std::vector<int>& plane_map,
                                             const ObjectPlaneEvidence& object,
                                             const PlaneMatchOptions& inlier,
                                             const DetectionOptions& d);

}  // namespace jr
