#pragma once
// Options of the joint reconstruction pipeline (docs/pipeline.md). The JSON config of
// `jointrecon run` maps one-to-one onto these structs (pipeline/config.h).
#include <cstdint>
#include <string>

#include "frontend/frontend.h"
#include "mapping/bundle_adjustment.h"
#include "mapping/map.h"
#include "mapping/photometric.h"
#include "registration/plane_hypotheses.h"
#include "registration/registration.h"

namespace jr {

// Object maps are small against the frame: of all frame points matched to an object map most
// are static points matched by chance, so the paper's 0.4 inlier ratio over the whole frame
// rejects correct object poses. Object maps use a mutual descriptor check and a lower ratio;
// segment RANSAC accepts the few matches of a small object's segment.
inline FrameRegistrationOptions DefaultObjectFrameRegistration() {
  FrameRegistrationOptions o;
  o.matcher.mutual = true;
  o.guided_when_predicted = true;  // constant-velocity prediction, descriptors as fallback
  o.ransac.min_inlier_ratio = 0.2;
  o.ransac.min_matches = 8;
  return o;
}
// Static map: the paper's 0.4 inlier ratio loses track on fast pans over new surfaces (chance
// matches of the new surfaces sink the ratio while the pose is right); an absolute inlier count
// keeps the acceptance test strict.
inline FrameRegistrationOptions DefaultStaticFrameRegistration() {
  FrameRegistrationOptions o;
  o.ransac.min_inlier_ratio = 0.2;
  o.ransac.min_inliers = 30;
  return o;
}
// Verifying a plane-triplet hypothesis (RegistrationConfig::plane_relocalisation): matching by
// projection under an exact-geometry pose, so a tight radius, and the paper's 0.4 inlier ratio
// (under a wrong hypothesis the nearest descriptors in the radius are chance matches).
inline FrameRegistrationOptions DefaultPlaneHypothesisVerification() {
  FrameRegistrationOptions o = DefaultObjectFrameRegistration();
  o.projection.radius_px = 10.0;
  o.predicted_planes = PlaneMatchOptions{5.0, 0.03};
  o.ransac.min_inlier_ratio = 0.4;
  return o;
}
inline SegmentRegistrationOptions DefaultObjectSegmentRegistration() {
  SegmentRegistrationOptions o;
  o.segment_ransac.min_matches = 6;
  o.final_ransac.min_matches = 8;
  o.final_ransac.min_inlier_ratio = 0.3;
  return o;
}

struct RegistrationConfig {
  // Frame-based registration to the static map (eq. 1-2).
  FrameRegistrationOptions frame = DefaultStaticFrameRegistration();
  FrameRegistrationOptions object_frame = DefaultObjectFrameRegistration();  // ... to object maps
  // Segment-based registration to every object map (eq. 3-4).
  SegmentRegistrationOptions segment = DefaultObjectSegmentRegistration();
  // Segment-based and frame-based poses of one object map "agree" (their inliers are fused)
  // within these bounds; otherwise the segment-based registration alone counts (paper).
  // Static map: when unguided matching fails, match by projection under the constant-velocity
  // prediction before relocalising over every keyframe.
  bool static_guided_fallback = true;
  // Segment-based registration to object maps (eq. 3-4); false: frame-based only (an ablation).
  bool segment_based = true;
  double fuse_max_translation_m = 0.02;  // > 0
  double fuse_max_rotation_deg = 2.0;    // > 0
  // Beyond the paper: an object map that neither registration found (a large rotation leaves
  // SIFT no correct match) is tried under pose hypotheses from triplets of its plane landmarks
  // matched to frame planes (registration/plane_hypotheses.h); each is verified by matching by
  // projection and RANSAC (plane_verification); plane_hypothesis_min_lead picks the winner.
  bool plane_relocalisation = true;
  // Among the verified hypotheses with at most this many inliers fewer than the most, the one
  // whose point inliers have the lowest median descriptor distance wins: a box's faces are
  // symmetric as planes, and on scene 1 (run seed 1) a pose turned by 120 deg verified with 8
  // inliers, as many as the right one; its point matches were worse (median SIFT distance 476
  // against 380). 0: the most inliers win (ties: the cheaper hypothesis). >= 0.
  int plane_hypothesis_min_lead = 2;
  // The hypotheses use the frame planes that are not inliers of the static registration; with
  // this, also those whose static landmark was made after the map's last tracked frame: while
  // an object map is lost, the static keyframes make static landmarks of the object, and once
  // it stands still they are static inliers, so without this the lost map is tried only in the
  // frame the object moved. (Those also include any second landmark the static map made of a
  // known surface in that time; the hypotheses take the max_frame_planes largest candidates. An
  // older landmark within the plane inlier thresholds is no test of that: on scene 1 the boxes
  // standing beside the red one have their tops in its top's plane, and excluding by it lost the
  // red box for good.)
  bool plane_hypotheses_on_recent_static = true;
  // The verification's matching by projection compares a frame point with every keyframe's
  // descriptor of a landmark (its nearest counts; the ratio test is between landmarks), not
  // only the creating one's: after a turn the creating view may be the furthest. Scene 1, run
  // seed 0, frame 45: the right hypothesis verified with 9 inliers instead of 7 (8 needed).
  bool plane_verification_views = true;
  // When no triplet hypothesis verifies with min_object_inliers: hypotheses from two frame
  // planes matched to two plane landmarks (PlanePairCandidates, at most plane_pair_max, >= 1) and
  // one point correspondence (Solve1Point2Planes), for a map that knows fewer than three of the
  // faces in view (after a turn a box shows a face its map never saw and hides one it knows).
  // Each 3D point of the two planes' segments is matched to its plane_pair_nearest nearest
  // landmarks (every keyframe's descriptor with plane_verification_views); every such match
  // gives a pose, supported by the points that agree with it by any of theirs (within the RANSAC
  // point threshold of plane_verification; at least plane_pair_min_support, >= 2, usually itself
  // included). The plane_pair_poses (1-16) best distinct ones whose map centroid lies behind and
  // near both planes (as for triplets) are verified like a triplet's, and compete with the
  // triplets that reached min_object_inliers. plane_pair_max caps the (frame pair, ordered
  // landmark pair) associations tried, largest frame pairs first.
  bool plane_pair_hypotheses = true;
  int plane_pair_max = 24;
  int plane_pair_min_support = 3;
  int plane_pair_nearest = 5;  // landmarks per frame point in the pair's tentative matches, >= 1
  int plane_pair_poses = 3;    // best distinct poses verified per pair, [1, 16]
  // A pose from a pair counts only with this many inliers beyond min_object_inliers, >= 0: pairs
  // give many more hypotheses than triplets, and each has a free slide only one point fixed.
  int plane_pair_extra_inliers = 2;
  // Photometric verification of the plane hypotheses (beyond the paper; ScorePhotometric in
  // mapping/photometric.h): object maps' keyframes keep the frame's smoothed grey image and depth,
  // and each hypothesis's pose carries the pixels of the segments of the frame planes associated
  // with the map's planes under it (MatchPlanes with the RANSAC plane thresholds) into the
  // keyframe that decides (ScorePhotometric). With a verdict (photometric.min_pixels co-visible
  // pixels): a triplet's pose with an NCC of at least photometric_min_ncc counts with
  // photometric_min_inliers (>= 3) point and plane inliers, below min_object_inliers and the
  // RANSAC inlier ratio (after a turn the right pose has few SIFT inliers: a face seen 50 deg off
  // matches badly); a pair's pose (weaker: one point fixes its slide) with min_object_inliers, the
  // check standing in for plane_pair_extra_inliers only. Such poses win over every pose without;
  // a pose below the NCC is rejected whatever its inliers (a box's symmetric wrong poses). Without
  // a verdict (too few co-visible pixels, or too little texture: photometric.min_contrast) the
  // inlier bars decide as without the check. On by default since session 25 (docs/pipeline.md,
  // step 3).
  bool photometric_verification = true;
  // With photometric_verification: an object map's frame-based pose with fewer than
  // min_object_inliers inliers (but at least photometric_min_inliers, and the frame-based RANSAC's
  // own object_frame.ransac.min_inliers) counts when the check agrees (NCC >= photometric_min_ncc)
  // on the frame segments of its inliers, if the fused and plane-hypothesis registrations failed
  // (a turning curved object: docs/pipeline.md, step 3).
  bool photometric_frame_poses = true;
  double photometric_min_ncc = 0.6;  // (-1, 1]
  int photometric_min_inliers = 5;
  PhotometricOptions photometric;
  PlaneHypothesisOptions plane_hypotheses;
  FrameRegistrationOptions plane_verification = DefaultPlaneHypothesisVerification();
  void Check() const;
};

// Moving-object detection (paper, "Moving Object Detection") and the extensions of issue 6.
struct DetectionOptions {
  bool enabled = true;
  // A segment is moving when, of its 3D points matched to static landmarks, at least this
  // fraction are outliers of the static registration ...
  double min_outlier_ratio = 0.7;  // (0, 1]
  // ... or, when at least large_segment_matched are matched, this lower fraction: a ratio over
  // many matches is firm evidence. Since the plane merge normal test a toy is one pure depth
  // segment instead of small facets, and it also holds the points near its rotation axis, still
  // static inliers in its first moving frame (the robot toy at frame 24: 23 outliers of 41
  // matches; detected there instead of 3 frames later). Over a few matches 0.5 is noise: 3 of 6
  // started a spurious map on two_objects (run seed 2).
  double min_outlier_ratio_large = 0.5;  // (0, 1]
  int large_segment_matched = 20;        // >= 1
  int min_matched = 3;                   // ... and at least this many matched, >= 1
  int min_outliers = 3;                  // ... and at least this many outliers, >= 1
  // Frames in a row with a detection before a map is initialised (1 = the paper: at once).
  int evidence_frames = 1;  // >= 1
  // Beyond the paper (b): split the moving segments into groups of consistent motion, one map
  // each. Two segments share a motion when one's motion moves the other's matched points to
  // their landmarks within this distance (median).
  bool split_by_motion = true;
  double motion_consistency_m = 0.03;  // m, > 0
  int min_group_points = 8;            // a new map needs this many 3D points, >= 3
  // A moving group whose motion is the motion of an object map tracked in this frame (since the
  // object's place before it moved, within motion_consistency_m) joins that map instead of
  // starting a new one: parts of an object its registration did not reach.
  bool join_tracked_by_motion = true;
  // A moving segment's group grows by touching segments (no depth jump over at least
  // min_adjacent_pixels pixel pairs) with at most max_adjacent_static_inliers static inliers.
  bool grow_to_adjacent = true;
  int min_adjacent_pixels = 20;         // >= 1
  int max_adjacent_static_inliers = 0;  // >= 0
  // A segment an object map claimed at least this fraction of (inliers, matched segment) and
  // that holds at most max_adjacent_static_inliers static inliers goes to that map as a whole.
  double min_claimed_fraction = 0.25;  // >= 0; above 1 turns it off
  // ... and so does a plane segment whose plane the object claimed (an inlier of its
  // registration or of a matched segment) and the static registration did not, with at least
  // whole_plane_min_points of its points, whatever fraction that is: a face is one rigid surface. A
  // face that turned into view holds few inliers (scene 1, frame 25: 6 of 31 points); the rest,
  // left to the static map, became static landmarks on the box. The points are a second line of
  // evidence: a floor patch next to the crate of two_objects_simultaneous was an inlier of the
  // crate's planes (frame 82).
  bool whole_claimed_planes = true;
  int whole_plane_min_points = 3;  // >= 1
  // A segment holding both static inliers and at least min_mixed_claims inliers of a tracked
  // object (an object touching static surface without a depth jump) is decided point by point
  // against the object's inliers of this frame and the static inliers with no object landmark
  // within mixed_inlier_radius_m (SplitMixedSegment in pipeline.h). 0 turns it off.
  int min_mixed_claims = 3;             // >= 0
  double mixed_inlier_radius_m = 0.02;  // m, > 0
  // Both (whole segments, neighbours of a tracked object) need the segment's 3D points to lie
  // within the object's extent in this frame (90th percentile landmark distance) plus this.
  double object_extent_margin_m = 0.25;  // m, >= 0
  // Repeated texture: a candidate whose apparent motion exceeds vacated_check_min_shift_m while
  // more than max_still_occupied of its landmarks' old places still show their surface is
  // rejected (consistent wrong matches, not motion).
  double vacated_check_min_shift_m = 0.05;  // m, > 0
  double max_still_occupied = 0.6;          // [0, 1]
  // ... unless fewer than half of the occupied old places show a twin of their landmark: a frame
  // keypoint within texture_twin_radius_px whose descriptor is within texture_twin_distance_factor
  // times the outlier match's own distance of the landmark's (a repeated texture repeats there;
  // a box that slid along its own face shows another part of its texture: scene 1, render seed
  // 11, fast preset, frame 15).
  bool texture_twins = true;
  double texture_twin_radius_px = 4.0;         // px, > 0
  double texture_twin_distance_factor = 1.25;  // > 0
  // A group of moving candidates (one motion) that fewer than weak_candidate_outliers outliers
  // support, none of whose old places show it left them (fewer than 3 checked, more than
  // max_still_occupied still occupied, or a median shift within vacated_check_min_shift_m, too
  // small for a vacated place to be evidence), starts a map only if one of those outliers' static
  // landmarks was also a moving outlier of a candidate in the previous frame (a frame that did
  // not reach detection breaks the chain); it may still join a tracked map by its motion. One
  // frame of noise gave such a group (static_only with the fast preset, render seed 7: 3 of 3
  // outliers, a 2 cm shift, all 3 old places still occupied); the weak candidates of real movers
  // in the shipped scenes showed vacated places (scene 1's box at frame 15: 3-4 outliers, at most
  // half of their old places occupied). 0 turns it off.
  int weak_candidate_outliers = 5;  // >= 0
  // A segment that looks moving (its matched static landmarks mostly outliers, by the ratios
  // above) but starts no map in this frame (its outliers share no motion, a weak group waits for
  // a second frame, or evidence_frames are not complete) adds nothing to the static map in this
  // frame: its points and plane neither observe nor create static landmarks, so a mover whose
  // first frame gave too little evidence still matches its old landmarks in the next (scene 1
  // rendered with seed 11: 3 of the box's 21 points matched at frame 15; latency 20 -> 2). For
  // at most this many frames in a row (a segment whose matched landmarks were held back that
  // often goes to the static map in this frame): a static patch with a few biased landmarks must
  // not stay unrefreshed until its outliers happen to agree (static_only, render seed 12, fast
  // preset: with no limit, a map at frame 29). 0 turns it off.
  int hold_back_frames = 1;              // >= 0
  double max_adjacent_size_ratio = 1.0;  // neighbour pixels / object pixels so far, > 0
  // Beyond the paper (a): static landmarks the new object's measurements matched, and static
  // keyframe segments mostly made of them, leave the static map; so do the static plane
  // landmarks of its planes (ObjectPlaneLandmarks in pipeline.h): a static inlier of a
  // moving segment's plane that is the plane of a static keyframe segment holding at least
  // min_plane_evidence of the object's matched point landmarks, and a plane matched at the
  // object's place before it moved, seen there within plane_centroid_distance_m.
  bool move_static_landmarks = true;
  double segment_removal_fraction = 0.5;   // (0, 1]
  int min_plane_evidence = 3;              // >= 1
  double plane_centroid_distance_m = 0.1;  // m, > 0
  // An object map that relocalises takes back the static landmarks created while it was lost
  // that are static inliers of its own registration inliers of that frame (with
  // segment_removal_fraction).
  bool reclaim_on_relocalisation = true;
  // Beyond the paper: where a detected object stood before it moved (objects_history/, written
  // at the end of the run, not online) is refitted then to the static point landmarks at its old
  // place (those it took over, and those still in the static map that were made before its map
  // within history_radius_m of one of its landmarks placed by the detection's motion), matched
  // by descriptor to its map's landmarks, instead of resting on the few outliers whose shared
  // motion detected it (scene 1 rendered with seed 11: 3 of them; rotation error 2.2 -> 0.4
  // deg). Kept only when at least refit_history_min_inliers pairs fit.
  bool refit_history = true;
  int refit_history_min_inliers = 6;  // >= 3
  double history_radius_m = 0.05;     // m, > 0
  int max_object_maps = 8;            // >= 0
  void Check() const;
};

struct InitOptions {
  // PNG mask (non-zero = object) seeding object map 1 on frame 0 from the segments that overlap
  // it by more than min_overlap of their pixels (paper, scene 3). Empty: no seeding.
  std::string object_mask;
  double min_overlap = 0.5;  // (0, 1]
  void Check() const;
};

// The front end with its extra geometry thread (results do not depend on it).
inline FrontendOptions DefaultPipelineFrontend() {
  FrontendOptions f;
  f.num_threads = 2;
  return f;
}

struct PipelineOptions {
  FrontendOptions frontend = DefaultPipelineFrontend();
  std::string vocabulary = "scenes/vocab/default_k64.vocab";  // VLAD vocabulary file
  RegistrationConfig registration;
  MappingOptions mapping;
  DetectionOptions detection;
  InitOptions init;
  BundleAdjustmentOptions ba;
  // An object map with fewer inliers than this is not localised in a frame.
  int min_object_inliers = 8;  // >= 3
  // Pipeline::ProcessFrame with a next frame: that frame's loading and front end run on a worker
  // thread during this frame's registration and mapping (same outputs; docs/pipeline.md).
  bool overlap_frontend = true;
  void Check() const;
};

}  // namespace jr
