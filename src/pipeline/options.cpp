#include "pipeline/options.h"

#include "core/error.h"

namespace jr {

void RegistrationConfig::Check() const {
  frame.Check();
  object_frame.Check();
  segment.Check();
  plane_hypotheses.Check();
  plane_verification.Check();
  JR_CHECK(fuse_max_translation_m > 0, "registration.fuse_max_translation_m must be > 0");
  JR_CHECK(fuse_max_rotation_deg > 0, "registration.fuse_max_rotation_deg must be > 0");
  JR_CHECK(plane_hypothesis_min_lead >= 0, "registration.plane_hypothesis_min_lead must be >= 0");
  JR_CHECK(plane_pair_max >= 1, "registration.plane_pair_max must be >= 1");
  JR_CHECK(plane_pair_min_support >= 2, "registration.plane_pair_min_support must be >= 2");
  JR_CHECK(plane_pair_nearest >= 1, "registration.plane_pair_nearest must be >= 1");
  JR_CHECK(plane_pair_poses >= 1 && plane_pair_poses <= 16,
           "registration.plane_pair_poses must be in [1, 16]");
  JR_CHECK(plane_pair_extra_inliers >= 0, "registration.plane_pair_extra_inliers must be >= 0");
  JR_CHECK(photometric_min_ncc > -1.0 && photometric_min_ncc <= 1.0,
           "registration.photometric_min_ncc must be in (-1, 1]");
  JR_CHECK(photometric_min_inliers >= 3, "registration.photometric_min_inliers must be >= 3");
  photometric.Check();
}

void DetectionOptions::Check() const {
  JR_CHECK(min_outlier_ratio > 0 && min_outlier_ratio <= 1,
           "detection.min_outlier_ratio must be in (0, 1]");
  JR_CHECK(min_outlier_ratio_large > 0 && min_outlier_ratio_large <= 1,
           "detection.min_outlier_ratio_large must be in (0, 1]");
  JR_CHECK(large_segment_matched >= 1, "detection.large_segment_matched must be >= 1");
  JR_CHECK(min_matched >= 1, "detection.min_matched must be >= 1");
  JR_CHECK(min_outliers >= 1, "detection.min_outliers must be >= 1");
  JR_CHECK(evidence_frames >= 1, "detection.evidence_frames must be >= 1");
  JR_CHECK(motion_consistency_m > 0, "detection.motion_consistency_m must be > 0");
  JR_CHECK(min_adjacent_pixels >= 1, "detection.min_adjacent_pixels must be >= 1");
  JR_CHECK(vacated_check_min_shift_m > 0, "detection.vacated_check_min_shift_m must be > 0");
  JR_CHECK(max_still_occupied >= 0 && max_still_occupied <= 1,
           "detection.max_still_occupied must be in [0, 1]");
  JR_CHECK(texture_twin_radius_px > 0, "detection.texture_twin_radius_px must be > 0");
  JR_CHECK(texture_twin_distance_factor > 0, "detection.texture_twin_distance_factor must be > 0");
  JR_CHECK(weak_candidate_outliers >= 0, "detection.weak_candidate_outliers must be >= 0");
  JR_CHECK(hold_back_frames >= 0, "detection.hold_back_frames must be >= 0");
  JR_CHECK(refit_history_min_inliers >= 3, "detection.refit_history_min_inliers must be >= 3");
  JR_CHECK(history_radius_m > 0, "detection.history_radius_m must be > 0");
  JR_CHECK(max_adjacent_size_ratio > 0, "detection.max_adjacent_size_ratio must be > 0");
  JR_CHECK(max_adjacent_static_inliers >= 0, "detection.max_adjacent_static_inliers must be >= 0");
  JR_CHECK(min_claimed_fraction >= 0, "detection.min_claimed_fraction must be >= 0");
  JR_CHECK(whole_plane_min_points >= 1, "detection.whole_plane_min_points must be >= 1");
  JR_CHECK(min_mixed_claims >= 0, "detection.min_mixed_claims must be >= 0");
  JR_CHECK(mixed_inlier_radius_m > 0, "detection.mixed_inlier_radius_m must be > 0");
  JR_CHECK(object_extent_margin_m >= 0, "detection.object_extent_margin_m must be >= 0");
  JR_CHECK(min_group_points >= 3, "detection.min_group_points must be >= 3");
  JR_CHECK(segment_removal_fraction > 0 && segment_removal_fraction <= 1,
           "detection.segment_removal_fraction must be in (0, 1]");
  JR_CHECK(min_plane_evidence >= 1, "detection.min_plane_evidence must be >= 1, got ",
           min_plane_evidence);
  JR_CHECK(plane_centroid_distance_m > 0, "detection.plane_centroid_distance_m must be > 0, got ",
           plane_centroid_distance_m);
  JR_CHECK(max_object_maps >= 0, "detection.max_object_maps must be >= 0");
}

void InitOptions::Check() const {
  JR_CHECK(min_overlap > 0 && min_overlap <= 1, "init.min_overlap must be in (0, 1]");
}

void PipelineOptions::Check() const {
  frontend.Check();
  registration.Check();
  mapping.Check();
  detection.Check();
  init.Check();
  ba.Check();
  JR_CHECK(min_object_inliers >= 3, "min_object_inliers must be >= 3");
}

}  // namespace jr
