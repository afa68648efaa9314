#pragma once
// Pose hypotheses from plane triplets, for relocalising a map whose point descriptors no longer
// match (beyond the paper): after a large rotation of a polyhedral object (a box turned by 50
// degrees), SIFT finds no correct match between the new view and the map, but the object's
// faces are still planes of the frame and of the map. Three frame planes with non-parallel
// normals, associated with three plane landmarks, fix the pose (Solve3Planes). The association
// is unknown, so every frame triple is tried against every ordered landmark triple; most are
// rejected cheaply:
//   - the pairwise angles between the three normals must agree (a rigid motion keeps them);
//   - after solving, each rotated normal must lie within the angle bound of its landmark's;
//   - the map's centroid, carried into the camera frame, must lie behind each of the three
//     frame planes (planes face the camera; the object's inside is on their far side) and within
//     `max_centroid_distance_m` of each plane's centroid (the faces belong to one object).
// The survivors are hypotheses only: the caller verifies each one against point appearance (for
// example guided matching and RANSAC) and keeps the best. Geometry alone cannot tell a box from
// the same box turned by 180 degrees.
// Cost: C(F, 3) frame triples (F <= max_frame_planes) times the agreeing ordered landmark pairs
// times L landmarks, each a table lookup, plus one 3x3 solve per agreeing triple. L is not capped:
// the object maps of the shipped scenes hold 3-13 plane landmarks; a map of a large polyhedral
// structure with many more would want a cap (e.g. its most observed planes). bench_registration
// (BM_PlaneTripletHypotheses, 12 frame planes, medians of 3): 0.015 ms for 4 landmarks, 0.20 ms
// for 13, 2.1 ms for 24.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "frontend/types.h"
#include "geometry/rigid3.h"
#include "registration/landmarks.h"
#include "registration/solvers.h"

namespace jr {

struct PlaneHypothesisOptions {
  double max_angle_mismatch_deg = 4.0;   // pairwise normal angles and rotated normals, > 0
  double max_centroid_distance_m = 0.3;  // frame plane centroid to the map centroid, > 0
  double max_behind_tolerance_m = 0.02;  // the centroid may lie this far in front of a plane, >= 0
  int max_frame_planes = 12;             // largest frame planes considered, >= 3
  int max_hypotheses = 8;                // best (lowest cost) kept, distinct poses, >= 1
  double distinct_translation_m = 0.02;  // hypotheses closer than both bounds are one, > 0
  double distinct_rotation_deg = 5.0;    // > 0
  DegeneracyOptions degeneracy;
  void Check() const;
};

struct PlaneHypothesis {
  Rigid3 map_from_camera;
  double cost = 0.0;  // worst rotated-normal angle (deg) / bound + centroid distance / bound
  std::array<int, 3> frame_planes{};  // indices into the frame's planes
  std::array<int, 3> landmarks{};     // indices into LandmarkSet::planes
};

// The centroid test of a pose hypothesis, for one frame plane: the map's centroid, carried into
// the camera frame (`centre_in_camera`), lies behind the plane (the object's inside is on its far
// side; up to max_behind_tolerance_m in front) and within max_centroid_distance_m of the plane's
// centroid. Used for triplets (PlaneTripletHypotheses) and for pair + point poses alike.
bool CentroidFitsFace(const PlaneMeasurement& plane, const Eigen::Vector3d& centre_in_camera,
                      const PlaneHypothesisOptions& options);

// candidates: indices into `planes` that may belong to the map (e.g. not inliers of another
// map); the largest `max_frame_planes` of them by pixel count are used. map_centroid: the mean
// (or median) of the map's point landmarks, in the map frame. Best first; deterministic.
std::vector<PlaneHypothesis> PlaneTripletHypotheses(const std::vector<PlaneMeasurement>& planes,
                                                    const std::vector<int>& candidates,
                                                    const std::vector<PlaneLandmark>& landmarks,
                                                    const Eigen::Vector3d& map_centroid,
                                                    const PlaneHypothesisOptions& options);

// A frame plane pair associated with a pair of plane landmarks (PlanePairCandidates).
struct PlanePair {
  std::array<int, 2> frame_planes{};  // indices into the frame's planes
  std::array<int, 2> landmarks{};     // indices into LandmarkSet::planes
  double angle_mismatch_deg = 0.0;    // |angle between the frame normals - between the landmarks'|
};

// Pairs for a map of which fewer than three planes are in view (a box turned so that one of the
// faces its map knows is hidden and one it never saw shows): two planes with non-parallel normals
// fix the rotation and the translation up to a line along their intersection, so a hypothesis
// also needs one point correspondence (Solve1Point2Planes; the caller finds it). Every unordered
// pair of the `max_frame_planes` largest candidates whose centroids are within twice
// max_centroid_distance_m of each other (faces of one object), against every ordered landmark
// pair whose normals' angle agrees within max_angle_mismatch_deg and which is not near-parallel
// (the degeneracy bound). The caller checks the map centroid against both planes once it has a
// pose, as PlaneTripletHypotheses does. Order: larger frame pairs (pixels of the smaller plane)
// first, then the smaller mismatch, then enumeration order (frame planes by size, landmarks by
// index); at most max_pairs (>= 1) associations, so a map with many mutually perpendicular planes
// spends them on the largest frame pairs. Deterministic.
std::vector<PlanePair> PlanePairCandidates(const std::vector<PlaneMeasurement>& planes,
                                           const std::vector<int>& candidates,
                                           const std::vector<PlaneLandmark>& landmarks,
                                           const PlaneHypothesisOptions& options, int max_pairs);

}  // namespace jr
