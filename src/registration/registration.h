#pragma once
// Frame-based and segment-based registration of one frame against one map (paper, section
// "Registration", eq. 1-4 and the final prediction-based refinement).
//
// Frame-based: all point measurements are matched to the landmarks by descriptor (or, given a
// predicted pose and guided matching, by projection), planes are associated under the
// predicted pose (or all pairs when there is no prediction and few planes), then hybrid RANSAC
// and refinement; planes are re-associated under the found pose before the last refinement.
// The caller passes the landmarks it wants matched (the map's last N keyframes for frame-based
// registration against the static map).
//
// Segment-based: for each frame segment with a VLAD vector, the top-k map segments by VLAD dot
// product are tried: descriptor matching and RANSAC between the segment's measurements and the
// map segment's landmarks (eq. 3-4). The successful segment poses, best first, predict the pose
// for prediction-based matching of all frame measurements against all map landmarks followed
// by RANSAC and refinement (eq. 1 with the predicted matches); its inliers may lie outside the
// segment.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "frontend/types.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "registration/landmarks.h"
#include "registration/matching.h"
#include "registration/ransac.h"

namespace jr {

struct MeasurementLandmark {
  int measurement = -1;      // index into FrameFeatures::points or ::planes
  LandmarkId landmark = -1;  // PointLandmark::id or PlaneLandmark::id
};

struct RegistrationTimings {
  double matching_ms = 0.0, ransac_ms = 0.0, refine_ms = 0.0, total_ms = 0.0;
};

struct RegistrationResult {
  bool success = false;
  std::string reason;  // empty on success
  Rigid3 map_from_camera;
  SolverKind solver = SolverKind::kNone;  // minimal solver of the winning RANSAC hypothesis
  std::vector<MeasurementLandmark> point_inliers;
  std::vector<MeasurementLandmark> plane_inliers;
  int num_point_matches = 0, num_plane_matches = 0;  // candidate correspondences
  int num_matched = 0;                               // distinct matched measurements
  int num_inliers = 0;                               // point + plane inliers
  double inlier_ratio = 0.0;
  double inlier_cost = 0.0;  // RansacResult::inlier_cost of the final pose
  int ransac_iterations = 0;
  RegistrationTimings timings;
};

struct FrameRegistrationOptions {
  MatcherOptions matcher;  // descriptor matching (unguided)
  // Guided matching: with a predicted pose, match points by projection instead of descriptors.
  bool guided_when_predicted = false;
  ProjectionMatchOptions projection;
  // Plane candidates under the predicted pose (loose: the prediction can be off by the motion).
  PlaneMatchOptions predicted_planes{30.0, 0.5};
  // Without a prediction all plane pairs are candidates when there are at most this many pairs.
  int max_unguided_plane_pairs = 64;  // >= 0
  RansacOptions ransac;
  void Check() const;
};

// `index`, when given, must have been built from map.descriptors (saves rebuilding the
// approximate index for every frame). Throws jr::Error on inconsistent inputs.
RegistrationResult RegisterFrame(
    const FrameFeatures& frame, const Intrinsics& camera, const LandmarkSet& map,
    const FrameRegistrationOptions& options, uint64_t seed,
    const std::optional<Rigid3>& predicted_map_from_camera = std::nullopt,
    const DescriptorIndex* index = nullptr);

// Registration with explicit point matches (query = frame point, train = landmark point) and
// plane pairs: builds correspondences, RANSAC, plane re-association under the pose, refinement.
RegistrationResult RegisterMatches(const FrameFeatures& frame, const Intrinsics& camera,
                                   const LandmarkSet& map,
                                   const std::vector<DescriptorMatch>& point_matches,
                                   const std::vector<IndexPair>& plane_pairs,
                                   const RansacOptions& ransac, uint64_t seed);

struct SegmentRegistrationOptions {
  int top_k = 3;                     // map segments retrieved per frame segment, >= 1
  double min_vlad_similarity = 0.0;  // VLAD dot product floor for retrieval, [-1, 1]
  int min_segment_points = 3;        // frame segments with fewer 3D points (and no plane) skipped
  MatcherOptions segment_matcher{MatcherOptions::Method::kExact};  // segment vs map segment
  RansacOptions segment_ransac;                                    // eq. 3-4
  int max_refinements = 3;            // successful segment poses tried as predictions, >= 1
  ProjectionMatchOptions projection;  // prediction-based matching of the final refinement
  PlaneMatchOptions predicted_planes{10.0, 0.1};
  RansacOptions final_ransac;    // the final RANSAC over all frame measurements
  double agreement_ratio = 0.5;  // a segment is "matched" when this fraction of its RANSAC
                                 // inliers are inliers of the final registration, (0, 1]
  // Beyond the paper: one more attempt per frame segment against the union of the landmarks of
  // its top_k retrieved map segments (a turning object shows each keyframe only part of the
  // face the frame sees, so one map segment alone can hold too few of its matches). Off by
  // default (the paper's registration): measured trade-off in docs/registration.md.
  bool union_of_top_k = false;
  // Prediction-based refinements with the same number of inliers: keep the one whose inliers fit
  // better (lower RegistrationResult::inlier_cost, the MSAC criterion) instead of the first
  // tried. Beyond the paper; off by default (false keeps the first, the paper's rule): measured
  // as neutral, docs/registration.md.
  bool tie_break_by_cost = false;
  void Check() const;
};

struct SegmentAttempt {
  int frame_segment = -1;
  int64_t map_segment = -1;  // MapSegment::id; -1 for the union of the top_k (union_of_top_k)
  double similarity = 0.0;   // VLAD dot product
  bool success = false;      // segment RANSAC succeeded
  std::string reason;
  Rigid3 map_from_camera;
  int num_matched = 0, num_inliers = 0;
  std::vector<MeasurementLandmark> point_inliers, plane_inliers;
};

struct SegmentRegistrationResult {
  RegistrationResult registration;       // final refined registration over all frame measurements
  std::vector<SegmentAttempt> attempts;  // every (frame segment, map segment) pair tried
  std::vector<int> matched_segments;     // frame segments whose successful RANSAC agrees with the
                                         // final pose (the paper's "matching segments")
  int chosen_attempt = -1;               // attempt whose pose predicted the final registration
  double retrieval_ms = 0.0, segment_ransac_ms = 0.0, refinement_ms = 0.0, total_ms = 0.0;
};

SegmentRegistrationResult RegisterSegments(const FrameFeatures& frame, const Intrinsics& camera,
                                           const LandmarkSet& map,
                                           const SegmentRegistrationOptions& options,
                                           uint64_t seed);

}  // namespace jr
