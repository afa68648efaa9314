#include "pipeline/config.h"

#include "core/error.h"

namespace jr {
namespace {

// One description per options struct, used in both directions: a Writer puts every field into
// a JSON object, a Reader takes every field out of one (JsonFields names the field at fault).
struct Writer {
  Json& j;
  void operator()(const char* k, int& v) { j[k] = v; }
  void operator()(const char* k, double& v) { j[k] = v; }
  void operator()(const char* k, bool& v) { j[k] = v; }
  void operator()(const char* k, uint64_t& v) { j[k] = v; }
  void operator()(const char* k, std::string& v) { j[k] = v; }
  void operator()(const char* k, MatcherOptions::Method& v) {
    j[k] = v == MatcherOptions::Method::kExact ? "exact" : "approximate";
  }
  template <class S>
  void operator()(const char* k, S& s) {
    Json sub = Json::object();
    Writer w{sub};
    Describe(s, w);
    j[k] = sub;
  }
};

struct Reader {
  JsonFields& f;
  void operator()(const char* k, int& v) { v = static_cast<int>(f.Int(k)); }
  void operator()(const char* k, double& v) { v = f.Number(k); }
  void operator()(const char* k, bool& v) {
    JR_CHECK(f.Has(k), f.Where(k) + ": missing");
    v = f.Bool(k, v);
  }
  void operator()(const char* k, uint64_t& v) {
    const long long x = f.Int(k);
    JR_CHECK(x >= 0, f.Where(k) + " must be >= 0");
    v = static_cast<uint64_t>(x);
  }
  void operator()(const char* k, std::string& v) { v = f.String(k); }
  void operator()(const char* k, MatcherOptions::Method& v) {
    const std::string s = f.String(k);
    JR_CHECK(s == "exact" || s == "approximate",
             f.Where(k) + " must be \"exact\" or \"approximate\", got \"" + s + "\"");
    v = s == "exact" ? MatcherOptions::Method::kExact : MatcherOptions::Method::kApproximate;
  }
  template <class S>
  void operator()(const char* k, S& s) {
    JsonFields sub = f.Object(k);
    Reader r{sub};
    Describe(s, r);
    sub.Finish();
  }
};

template <class V>
void Describe(DiscontinuityOptions& o, V& v) {
  v("k_sigma", o.k_sigma);
  v("relative", o.relative);
}
template <class V>
void Describe(PointOptions& o, V& v) {
  v("max_features", o.max_features);
  v("grid_cols", o.grid_cols);
  v("grid_rows", o.grid_rows);
  v("n_octave_layers", o.n_octave_layers);
  v("contrast_threshold", o.contrast_threshold);
  v("edge_threshold", o.edge_threshold);
  v("sigma", o.sigma);
  v("upsample", o.upsample);
  v("describe_kept_surplus", o.describe_kept_surplus);
  v("root_sift", o.root_sift);
  v("detector", o.detector);
  v("depth_window_radius", o.depth_window_radius);
  v("min_depth_support", o.min_depth_support);
  v("depth_consistency", o.depth_consistency);
}
template <class V>
void Describe(PlaneOptions& o, V& v) {
  v("block_size", o.block_size);
  v("max_missing_per_block", o.max_missing_per_block);
  v("discontinuity", o.discontinuity);
  v("mse_k_sigma", o.mse_k_sigma);
  v("mse_eps_m", o.mse_eps_m);
  v("block_mse_eps_m", o.block_mse_eps_m);
  v("block_bend_k_sigma", o.block_bend_k_sigma);
  v("block_bend_max_span", o.block_bend_max_span);
  v("block_step_k_sigma", o.block_step_k_sigma);
  v("block_step_eps_m", o.block_step_eps_m);
  v("max_merge_angle_deg", o.max_merge_angle_deg);
  v("merge_normal_k_sigma", o.merge_normal_k_sigma);
  v("merge_normal_eps_deg", o.merge_normal_eps_deg);
  v("merge_part_test", o.merge_part_test);
  v("min_plane_pixels", o.min_plane_pixels);
  v("refine", o.refine);
  v("refine_reach_blocks", o.refine_reach_blocks);
  v("refine_k_sigma", o.refine_k_sigma);
  v("support_k_sigma", o.support_k_sigma);
  v("refine_noise_along_normal", o.refine_noise_along_normal);
  v("support_noise_along_normal", o.support_noise_along_normal);
  v("noise_along_normal_min", o.noise_along_normal_min);
  v("refine_max_color_step", o.refine_max_color_step);
  v("debias_noise", o.debias_noise);
  v("debias_merge", o.debias_merge);
  v("fit_block_region_only", o.fit_block_region_only);
  v("max_rms_k_sigma", o.max_rms_k_sigma);
  v("rms_eps_m", o.rms_eps_m);
}
template <class V>
void Describe(DepthSegmentOptions& o, V& v) {
  v("discontinuity", o.discontinuity);
  v("min_pixels", o.min_pixels);
}
template <class V>
void Describe(VladOptions& o, V& v) {
  v("power_normalise", o.power_normalise);
  v("intra_normalise", o.intra_normalise);
}
template <class V>
void Describe(FrontendOptions& o, V& v) {
  v("min_depth_m", o.min_depth_m);
  v("max_depth_m", o.max_depth_m);
  v("points", o.points);
  v("extract_planes", o.extract_planes);
  v("planes", o.planes);
  v("extract_depth_segments", o.extract_depth_segments);
  v("depth_segments", o.depth_segments);
  v("vlad", o.vlad);
  v("num_threads", o.num_threads);
}
template <class V>
void Describe(MatcherOptions& o, V& v) {
  v("method", o.method);
  v("ratio", o.ratio);
  v("mutual", o.mutual);
  v("max_distance", o.max_distance);
  v("ivf_lists", o.ivf_lists);
  v("ivf_probes", o.ivf_probes);
  v("kmeans_iterations", o.kmeans_iterations);
  v("kmeans_sample", o.kmeans_sample);
  v("exact_below", o.exact_below);
  v("seed", o.seed);
}
template <class V>
void Describe(PlaneMatchOptions& o, V& v) {
  v("max_angle_deg", o.max_angle_deg);
  v("max_offset_m", o.max_offset_m);
}
template <class V>
void Describe(ProjectionMatchOptions& o, V& v) {
  v("radius_px", o.radius_px);
  v("ratio", o.ratio);
  v("max_distance", o.max_distance);
  v("min_depth_m", o.min_depth_m);
}
template <class V>
void Describe(DegeneracyOptions& o, V& v) {
  v("min_triangle_ratio", o.min_triangle_ratio);
  v("min_point_separation_m", o.min_point_separation_m);
  v("min_plane_angle_deg", o.min_plane_angle_deg);
}
template <class V>
void Describe(RefineOptions& o, V& v) {
  v("max_iterations", o.max_iterations);
  v("min_point_sigma_m", o.min_point_sigma_m);
  v("pixel_sigma", o.pixel_sigma);
  v("normal_sigma", o.normal_sigma);
  v("offset_sigma_m", o.offset_sigma_m);
  v("huber", o.huber);
  v("min_depth_m", o.min_depth_m);
}
template <class V>
void Describe(RansacOptions& o, V& v) {
  v("min_sigma_m", o.min_sigma_m);
  v("sigma_z_multiplier", o.sigma_z_multiplier);
  v("plane_max_angle_deg", o.plane_max_angle_deg);
  v("plane_max_offset_m", o.plane_max_offset_m);
  v("min_matches", o.min_matches);
  v("min_inlier_ratio", o.min_inlier_ratio);
  v("min_inliers", o.min_inliers);
  v("confidence", o.confidence);
  v("min_iterations", o.min_iterations);
  v("max_iterations", o.max_iterations);
  v("use_p3p", o.use_p3p);
  v("check_sample_consistency", o.check_sample_consistency);
  v("refine_rounds", o.refine_rounds);
  v("degeneracy", o.degeneracy);
  v("refine", o.refine);
}
template <class V>
void Describe(FrameRegistrationOptions& o, V& v) {
  v("matcher", o.matcher);
  v("guided_when_predicted", o.guided_when_predicted);
  v("projection", o.projection);
  v("predicted_planes", o.predicted_planes);
  v("max_unguided_plane_pairs", o.max_unguided_plane_pairs);
  v("ransac", o.ransac);
}
template <class V>
void Describe(SegmentRegistrationOptions& o, V& v) {
  v("top_k", o.top_k);
  v("min_vlad_similarity", o.min_vlad_similarity);
  v("min_segment_points", o.min_segment_points);
  v("segment_matcher", o.segment_matcher);
  v("segment_ransac", o.segment_ransac);
  v("max_refinements", o.max_refinements);
  v("projection", o.projection);
  v("predicted_planes", o.predicted_planes);
  v("final_ransac", o.final_ransac);
  v("agreement_ratio", o.agreement_ratio);
  v("union_of_top_k", o.union_of_top_k);
  v("tie_break_by_cost", o.tie_break_by_cost);
}
template <class V>
void Describe(PlaneHypothesisOptions& o, V& v) {
  v("max_angle_mismatch_deg", o.max_angle_mismatch_deg);
  v("max_centroid_distance_m", o.max_centroid_distance_m);
  v("max_behind_tolerance_m", o.max_behind_tolerance_m);
  v("max_frame_planes", o.max_frame_planes);
  v("max_hypotheses", o.max_hypotheses);
  v("distinct_translation_m", o.distinct_translation_m);
  v("distinct_rotation_deg", o.distinct_rotation_deg);
  v("degeneracy", o.degeneracy);
}
template <class V>
void Describe(PhotometricOptions& o, V& v) {
  v("pixel_stride", o.pixel_stride);
  v("max_depth_diff_m", o.max_depth_diff_m);
  v("min_pixels", o.min_pixels);
  v("blur_sigma_px", o.blur_sigma_px);
  v("min_contrast", o.min_contrast);
}
template <class V>
void Describe(RegistrationConfig& o, V& v) {
  v("frame", o.frame);
  v("object_frame", o.object_frame);
  v("segment", o.segment);
  v("static_guided_fallback", o.static_guided_fallback);
  v("segment_based", o.segment_based);
  v("fuse_max_translation_m", o.fuse_max_translation_m);
  v("fuse_max_rotation_deg", o.fuse_max_rotation_deg);
  v("plane_relocalisation", o.plane_relocalisation);
  v("plane_hypothesis_min_lead", o.plane_hypothesis_min_lead);
  v("plane_hypotheses_on_recent_static", o.plane_hypotheses_on_recent_static);
  v("plane_verification_views", o.plane_verification_views);
  v("plane_pair_hypotheses", o.plane_pair_hypotheses);
  v("plane_pair_max", o.plane_pair_max);
  v("plane_pair_min_support", o.plane_pair_min_support);
  v("plane_pair_nearest", o.plane_pair_nearest);
  v("plane_pair_poses", o.plane_pair_poses);
  v("plane_pair_extra_inliers", o.plane_pair_extra_inliers);
  v("photometric_verification", o.photometric_verification);
  v("photometric_frame_poses", o.photometric_frame_poses);
  v("photometric_min_ncc", o.photometric_min_ncc);
  v("photometric_min_inliers", o.photometric_min_inliers);
  v("photometric", o.photometric);
  v("plane_hypotheses", o.plane_hypotheses);
  v("plane_verification", o.plane_verification);
}
template <class V>
void Describe(KeyframePolicyOptions& o, V& v) {
  v("min_translation_m", o.min_translation_m);
  v("min_rotation_deg", o.min_rotation_deg);
}
template <class V>
void Describe(MappingOptions& o, V& v) {
  v("keyframes", o.keyframes);
  v("local_keyframes", o.local_keyframes);
}
template <class V>
void Describe(DetectionOptions& o, V& v) {
  v("enabled", o.enabled);
  v("min_outlier_ratio", o.min_outlier_ratio);
  v("min_outlier_ratio_large", o.min_outlier_ratio_large);
  v("large_segment_matched", o.large_segment_matched);
  v("min_matched", o.min_matched);
  v("min_outliers", o.min_outliers);
  v("evidence_frames", o.evidence_frames);
  v("split_by_motion", o.split_by_motion);
  v("motion_consistency_m", o.motion_consistency_m);
  v("min_group_points", o.min_group_points);
  v("join_tracked_by_motion", o.join_tracked_by_motion);
  v("grow_to_adjacent", o.grow_to_adjacent);
  v("min_adjacent_pixels", o.min_adjacent_pixels);
  v("max_adjacent_static_inliers", o.max_adjacent_static_inliers);
  v("min_claimed_fraction", o.min_claimed_fraction);
  v("whole_claimed_planes", o.whole_claimed_planes);
  v("whole_plane_min_points", o.whole_plane_min_points);
  v("min_mixed_claims", o.min_mixed_claims);
  v("mixed_inlier_radius_m", o.mixed_inlier_radius_m);
  v("object_extent_margin_m", o.object_extent_margin_m);
  v("max_adjacent_size_ratio", o.max_adjacent_size_ratio);
  v("vacated_check_min_shift_m", o.vacated_check_min_shift_m);
  v("max_still_occupied", o.max_still_occupied);
  v("texture_twins", o.texture_twins);
  v("texture_twin_radius_px", o.texture_twin_radius_px);
  v("texture_twin_distance_factor", o.texture_twin_distance_factor);
  v("weak_candidate_outliers", o.weak_candidate_outliers);
  v("hold_back_frames", o.hold_back_frames);
  v("move_static_landmarks", o.move_static_landmarks);
  v("segment_removal_fraction", o.segment_removal_fraction);
  v("min_plane_evidence", o.min_plane_evidence);
  v("plane_centroid_distance_m", o.plane_centroid_distance_m);
  v("reclaim_on_relocalisation", o.reclaim_on_relocalisation);
  v("refit_history", o.refit_history);
  v("refit_history_min_inliers", o.refit_history_min_inliers);
  v("history_radius_m", o.history_radius_m);
  v("max_object_maps", o.max_object_maps);
}
template <class V>
void Describe(InitOptions& o, V& v) {
  v("object_mask", o.object_mask);
  v("min_overlap", o.min_overlap);
}
template <class V>
void Describe(BundleAdjustmentOptions& o, V& v) {
  v("mode", o.mode);
  v("every_keyframes", o.every_keyframes);
  v("max_iterations", o.max_iterations);
  v("window_keyframes", o.window_keyframes);
  v("huber", o.huber);
  v("min_point_sigma_m", o.min_point_sigma_m);
  v("pixel_sigma", o.pixel_sigma);
  v("normal_sigma", o.normal_sigma);
  v("offset_sigma_m", o.offset_sigma_m);
  v("use_2d_points", o.use_2d_points);
  v("use_planes", o.use_planes);
  v("min_keyframes", o.min_keyframes);
  v("async_priority", o.async_priority);
}
template <class V>
void Describe(PipelineOptions& o, V& v) {
  v("frontend", o.frontend);
  v("vocabulary", o.vocabulary);
  v("registration", o.registration);
  v("mapping", o.mapping);
  v("detection", o.detection);
  v("init", o.init);
  v("ba", o.ba);
  v("min_object_inliers", o.min_object_inliers);
  v("overlap_frontend", o.overlap_frontend);
}

}  // namespace

Json PipelineOptionsToJson(const PipelineOptions& options) {
  PipelineOptions copy = options;
  Json j = Json::object();
  Writer w{j};
  Describe(copy, w);
  return j;
}

PipelineOptions PipelineOptionsFromJson(const Json& j, const std::string& source) {
  JR_CHECK(j.is_object(), source + ": the config must be a JSON object");
  PipelineOptions o;
  JsonFields f(j, source);
  Reader r{f};
  Describe(o, r);
  f.Finish();
  return o;
}

ResolvedConfig ResolvePipelineConfig(const std::string& config_file,
                                     const std::vector<std::string>& set_overrides) {
  Json j = PipelineOptionsToJson(PipelineOptions{});
  if (!config_file.empty()) MergeStrict(j, LoadJsonFile(config_file), config_file);
  for (const std::string& s : set_overrides) ApplySetOverride(j, s);
  ResolvedConfig rc;
  rc.options = PipelineOptionsFromJson(j, config_file.empty() ? "config" : config_file);
  rc.options.Check();
  rc.json = j;
  return rc;
}

FrontendOptions ResolveFrontendOptions(const std::vector<std::string>& set_overrides, bool fast) {
  std::vector<std::string> sets;
  if (fast) {
    for (const std::string& s : FastPresetSets()) {
      if (s.rfind("frontend.", 0) == 0) sets.push_back(s);
    }
  }
  for (const std::string& s : set_overrides) {
    JR_CHECK(s.rfind("frontend.", 0) == 0, "--set ", s,
             ": only front-end options (frontend.*) apply here");
    sets.push_back(s);
  }
  return ResolvePipelineConfig("", sets).options.frontend;
}

std::vector<std::string> FastPresetSets() {
  return {"frontend.points.upsample=false", "ba.window_keyframes=10"};
}

}  // namespace jr
