#pragma once
// Scoring of the frame front end (issue 4, "Acceptance") on rendered sequences of a shipped scene:
// planes against the scene's TRUE planes (every quad and box face of the scene description, in the
// camera frame of each frame), plane purity and moving-object coverage against the instance masks,
// 3D points against the noise-free render, and VLAD retrieval of object segments among the
// segments of the frames seen before. The front end itself is passed in as a function, so this
// layer scores any configuration (and does not link the front end).
#include <Eigen/Core>
#include <functional>
#include <map>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "frontend/types.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "io/json.h"
#include "io/sequence.h"
#include "scene/scene.h"

namespace jr::eval {

// One planar face of the scene: n.x + d = 0 in the camera frame (d > 0: oriented to the camera).
struct TruePlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  int gt_id = 0;            // mask id of what the face belongs to (0: static scene)
  std::string name;         // "static[3].+x", "object 2 (box1).-z", ...
  Rigid3 face_from_camera;  // face frame: origin at the face centre, z = outward normal
  Eigen::Vector2d half_size = Eigen::Vector2d::Zero();  // m, along the face's x and y
};

// Every quad and every box face of the scene (statics, and object models posed by
// world_from_object; objects without a pose are skipped), in the camera frame.
std::vector<TruePlane> TruePlanesInCamera(const Scene& scene, const Rigid3& world_from_camera,
                                          const std::map<int, Rigid3>& world_from_object);

struct FrontendQualityOptions {
  double min_plane_fraction = 0.01;  // planes covering at least this fraction of the image scored
  double face_tolerance_m = 0.005;   // a noise-free point lies on a face within this distance
  double face_margin_m = 0.01;       // and within the face rectangle grown by this margin
  double min_match_fraction =
      0.5;                      // a plane matches a face when this share of its pixels lie on it
  int min_object_pixels = 200;  // objects with fewer visible pixels are not scored
  double pure_segment = 0.9;    // coverage counts segments at least this pure
  int edge_radius_px = 4;       // points with a depth edge / hole this close are skipped
  double edge_relative_jump = 0.05;  // depth edge: max - min > this * min within the radius
  double point_k_sigma = 3.0;        // a 3D point is right when |z - z_true| <= k sigma_Z(z_true)
  int vlad_map_frames = 1000;        // the "map": segments of at most this many earlier frames
  // Acceptance thresholds (issue 4).
  double max_normal_deg = 2.0, max_offset_m = 0.015, min_purity = 0.95, min_coverage = 0.8,
         min_point_fraction = 0.99;
  void Check() const;
};

struct PlaneScore {
  int plane = -1;  // index into FrameFeatures::planes
  int pixel_count = 0;
  double image_fraction = 0.0;
  double purity = 0.0;  // fraction of inlier pixels from the majority mask id
  int gt_id = -1;
  int true_plane = -1;          // index into the frame's TruePlanesInCamera, -1: no face matched
  double match_fraction = 0.0;  // share of the inlier pixels on that face
  std::string true_name;
  // Where the other inlier pixels lie (diagnostics): the runner-up face and no face at all.
  std::string second_name;
  double second_fraction = 0.0, no_face_fraction = 0.0;
  double normal_error_deg = 0.0;
  double offset_error_m = 0.0;    // |d - d_true|
  double centroid_error_m = 0.0;  // distance of the plane's centroid to the true plane
};

struct ObjectCoverage {
  int id = 0;
  int visible_pixels = 0;
  double coverage = 0.0;  // fraction covered by segments of purity >= pure_segment of this id
};

struct FrameQuality {
  int frame = 0;
  std::vector<PlaneScore> planes;  // every plane (filter on image_fraction for the criterion)
  std::vector<ObjectCoverage> objects;
  int points_3d = 0, points_scored = 0, points_within = 0;
  int vlad_queries = 0, vlad_hit1 = 0, vlad_hit3 = 0, vlad_hit5 = 0;
  double vlad_rank_sum = 0.0;  // sum over queries of the 1-based rank of the first right segment
  double vlad_db_sum = 0.0;    // sum over queries of the map's size (segments with a VLAD)
  double plane_ms = 0.0;       // front-end plane time, as reported by the front end
};

// Scores one frame's features against its truth: clean_depth CV_32F metres (noise-free render),
// mask16 the instance mask. Throws jr::Error on sizes or types that disagree.
FrameQuality ScoreFrame(const FrameFeatures& features, const cv::Mat& clean_depth,
                        const cv::Mat& mask16, const Intrinsics& intrinsics,
                        const std::vector<TruePlane>& true_planes,
                        const std::vector<int>& moving_ids, const FrontendQualityOptions& options);

struct QualitySummary {
  int frames = 0;
  int big_planes = 0, big_planes_matched = 0;
  double normal_error_mean_deg = 0, normal_error_max_deg = 0;
  double offset_error_mean_m = 0, offset_error_max_m = 0;
  double centroid_error_max_m = 0;
  double purity_min = 1.0;      // over planes >= min_plane_fraction
  double purity_min_all = 1.0;  // over every plane
  int object_frames = 0;
  double coverage_min = 1.0, coverage_mean = 0.0;
  int points_scored = 0, points_within = 0;
  double point_fraction = 1.0;
  int vlad_queries = 0;
  double recall1 = 0, recall3 = 0, recall5 = 0, vlad_mean_rank = 0, vlad_mean_db = 0;
  double plane_ms_mean = 0, plane_ms_max = 0;
  bool pass_normal = true, pass_offset = true, pass_purity = true, pass_coverage = true,
       pass_points = true;
};

struct SequenceQuality {
  std::string name;
  std::vector<FrameQuality> frames;
  QualitySummary summary;
};

// The front end under test: features of one frame; plane_ms (optional) receives its plane time.
using FrontendFn = std::function<FrameFeatures(const RgbdFrame& frame, double* plane_ms)>;

// Scores every frame of `noisy` (the sequence the front end sees) against `clean` (the same scene
// rendered without noise: same frames) and the scene description. VLAD: each pure object segment
// is a query against the segments of the earlier frames (the map); counted when the map holds a
// pure segment of the same object.
SequenceQuality ScoreSequence(const Scene& scene, const Sequence& noisy, const Sequence& clean,
                              const FrontendFn& frontend, const FrontendQualityOptions& options);

QualitySummary Summarize(const std::vector<FrameQuality>& frames,
                         const FrontendQualityOptions& options);

Json ToJson(const SequenceQuality& q);

}  // namespace jr::eval
