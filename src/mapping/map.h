#pragma once
// One map of the joint reconstruction (paper, "Map Update and Bundle Adjustment"): keyframes with
// their measurements, point and plane landmarks in the map frame, and per keyframe its segments
// with VLAD descriptors. The static map's frame is the camera frame of its first keyframe; an
// object map's frame is the camera frame of the frame that created it. Everything refers to
// everything else by id (LandmarkId, KeyframeId), never by pointer, so maps copy cheaply into
// bundle-adjustment snapshots.
//
// Pose convention as in registration: map_from_camera * p_in_camera = p_in_map; planes
// n.x + d = 0 map as n_map = R n_cam, d_map = d_cam - n_map.t.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "frontend/types.h"
#include "geometry/rigid3.h"
#include "registration/landmarks.h"
#include "registration/registration.h"

namespace jr {

using KeyframeId = int;
using MapId = int;

struct Observation {
  KeyframeId keyframe = -1;
  int measurement = -1;  // index into Keyframe::points (or ::planes)
};

struct MapPoint {
  LandmarkId id = -1;
  Eigen::Vector3d p_in_map = Eigen::Vector3d::Zero();  // m
  cv::Mat descriptor;                                  // 1 x D CV_32F, of the creating measurement
  std::vector<Observation> observations;
  int first_frame = -1;     // frame index of the creating measurement
  double u = 0.0, v = 0.0;  // px, keypoint of the creating measurement
};

struct MapPlane {
  LandmarkId id = -1;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, map frame
  double d = 0.0;                                     // m
  std::vector<Observation> observations;
  int first_frame = -1;
  double u = 0.0, v = 0.0;  // px, projection of the creating plane's centroid
};

struct KeyframeSegment {
  int64_t id = -1;  // unique within the map
  std::vector<LandmarkId> point_ids;
  std::vector<LandmarkId> plane_ids;
  std::vector<float> vlad;
};

struct Keyframe {
  KeyframeId id = -1;
  int frame = -1;          // sequence frame index
  double timestamp = 0.0;  // s
  Rigid3 map_from_camera;
  std::vector<PointMeasurement> points;  // the measurements the frame gave this map
  cv::Mat descriptors;                   // one row per entry of points
  std::vector<PlaneMeasurement> planes;
  std::vector<LandmarkId> point_landmark;  // per entry of points: its landmark, or -1 (2D points)
  std::vector<LandmarkId> plane_landmark;  // per entry of planes
  std::vector<KeyframeSegment> segments;
  // With registration.photometric_verification, object maps' keyframes keep the frame's
  // PhotometricImage (CV_8U) and its depth (CV_32F, metres) on the pixels of the segments that
  // were this map's (0 elsewhere: only the map's own surface is co-visible), for
  // ScorePhotometric; else empty. Both are cropped to the bounding box of those pixels (an
  // object is a small part of the frame: 1.5 MB a keyframe uncropped at 640x480), whose top-left
  // frame pixel is image_origin: image(v, u) is frame pixel (u + image_origin.x, v +
  // image_origin.y). Empty if the map had no pixel in the frame.
  cv::Mat image;
  cv::Mat depth;
  cv::Point image_origin{0, 0};
};

class Map {
 public:
  explicit Map(MapId id = 0) : id_(id) {}
  MapId id() const { return id_; }
  int created_frame = -1;  // frame in which the map was initialised

  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  std::vector<Keyframe>& mutable_keyframes() { return keyframes_; }
  const std::map<LandmarkId, MapPoint>& points() const { return points_; }
  std::map<LandmarkId, MapPoint>& mutable_points() { return points_; }
  const std::map<LandmarkId, MapPlane>& planes() const { return planes_; }
  std::map<LandmarkId, MapPlane>& mutable_planes() { return planes_; }

  LandmarkId NewLandmarkId() { return next_landmark_++; }
  int64_t NewSegmentId() { return next_segment_++; }
  KeyframeId NextKeyframeId() const { return static_cast<KeyframeId>(keyframes_.size()); }

  // Removes landmarks (and their references from keyframes and segments).
  void RemovePoints(const std::vector<LandmarkId>& ids);
  void RemovePlanes(const std::vector<LandmarkId>& ids);

 private:
  MapId id_;
  std::vector<Keyframe> keyframes_;  // KeyframeId = index
  std::map<LandmarkId, MapPoint> points_;
  std::map<LandmarkId, MapPlane> planes_;
  LandmarkId next_landmark_ = 0;
  int64_t next_segment_ = 0;
};

struct KeyframePolicyOptions {
  double min_translation_m = 0.05;  // a new keyframe needs this distance from every keyframe, > 0
  double min_rotation_deg = 5.0;    // ... or this rotation, > 0
  void Check() const;
};

struct MappingOptions {
  KeyframePolicyOptions keyframes;
  int local_keyframes = 5;      // N: frame-based registration uses the last N keyframes, >= 1
  bool create_from_2d = false;  // reserved: 2D points never create landmarks (no depth)
  void Check() const;
};

// True when map_from_camera differs from every keyframe of the map by more than the translation
// or rotation threshold (always true for an empty map).
bool NeedsKeyframe(const Map& map, const Rigid3& map_from_camera,
                   const KeyframePolicyOptions& options);

// What one frame gives one map (Algorithm 1, lines 25-26).
struct MapUpdateInput {
  int frame = -1;
  double timestamp = 0.0;
  Rigid3 map_from_camera;
  const FrameFeatures* features = nullptr;
  const Intrinsics* camera = nullptr;
  std::vector<int> points;  // point measurements classified to this map
  std::vector<int> planes;  // plane measurements classified to this map
  // Registration inliers: measurement -> landmark of this map (others are ignored).
  std::vector<MeasurementLandmark> point_matches;
  std::vector<MeasurementLandmark> plane_matches;
  bool force_keyframe = false;  // map initialisation
  cv::Mat image, depth;         // copied into the keyframe, cropped (Keyframe::image; depth on
                                // this map's segments only) when depth is given; image alone: none
};

struct MapUpdateResult {
  bool keyframe_added = false;
  KeyframeId keyframe = -1;
  int new_points = 0, new_planes = 0, new_observations = 0;
};

// Adds a keyframe when the policy (or force_keyframe) says so: matched measurements add
// observations to their landmarks, the rest become landmarks (3D points and planes only); the
// frame segments holding measurements of this map become keyframe segments with their VLAD.
MapUpdateResult UpdateMap(Map* map, const MapUpdateInput& input, const MappingOptions& options);

// The registration view of a map: landmarks observed in the last `last_n` keyframes and their
// segments (last_n <= 0: every landmark and every keyframe's segments, for relocalisation).
LandmarkSet BuildLandmarkSet(const Map& map, int last_n);

struct MapStats {
  int keyframes = 0, point_landmarks = 0, plane_landmarks = 0;
};
MapStats Stats(const Map& map);

}  // namespace jr
