#include "registration/registration.h"

#include <algorithm>
#include <numeric>
#include <unordered_map>

#include "core/error.h"
#include "core/rng.h"
#include "core/timer.h"

namespace jr {
namespace {

void CheckFrame(const FrameFeatures& frame) {
  JR_CHECK(frame.points.empty() || frame.descriptors.rows == static_cast<int>(frame.points.size()),
           "FrameFeatures.descriptors has ", frame.descriptors.rows, " rows for ",
           frame.points.size(), " points");
  JR_CHECK(frame.descriptors.empty() || frame.descriptors.type() == CV_32F,
           "FrameFeatures.descriptors must be CV_32F");
  for (size_t s = 0; s < frame.segments.size(); ++s) {
    for (int p : frame.segments[s].points)
      JR_CHECK(p >= 0 && p < static_cast<int>(frame.points.size()), "FrameFeatures.segments[", s,
               "].points: index ", p, " out of range");
    JR_CHECK(frame.segments[s].plane < static_cast<int>(frame.planes.size()),
             "FrameFeatures.segments[", s, "].plane: index out of range");
  }
}

RegistrationResult FromRansac(const Correspondences& corrs, const LandmarkSet& map,
                              const RansacResult& r) {
  RegistrationResult out;
  out.success = r.success;
  out.reason = r.reason;
  out.map_from_camera = r.map_from_camera;
  out.solver = r.solver;
  out.num_point_matches = static_cast<int>(corrs.points.size());
  out.num_plane_matches = static_cast<int>(corrs.planes.size());
  out.num_matched = r.num_matched;
  out.num_inliers = r.num_inliers;
  out.inlier_ratio = r.inlier_ratio;
  out.inlier_cost = r.inlier_cost;
  out.ransac_iterations = r.iterations;
  out.timings.ransac_ms = r.ransac_ms;
  out.timings.refine_ms = r.refine_ms;
  for (size_t i = 0; i < r.point_inliers.size(); ++i)
    if (r.point_inliers[i])
      out.point_inliers.push_back(
          {corrs.points[i].measurement, map.points[corrs.points[i].landmark].id});
  for (size_t i = 0; i < r.plane_inliers.size(); ++i)
    if (r.plane_inliers[i])
      out.plane_inliers.push_back(
          {corrs.planes[i].measurement, map.planes[corrs.planes[i].landmark].id});
  return out;
}

Correspondences Build(const FrameFeatures& frame, const Intrinsics& camera, const LandmarkSet& map,
                      const std::vector<DescriptorMatch>& pm, const std::vector<IndexPair>& lm) {
  Correspondences c;
  c.camera = camera;
  c.points.reserve(pm.size());
  for (const auto& m : pm)
    c.points.push_back(MakePointCorrespondence(frame.points[m.query], m.query, map.points[m.train],
                                               m.train, camera));
  for (const auto& p : lm)
    c.planes.push_back(MakePlaneCorrespondence(frame.planes[p.measurement], p.measurement,
                                               map.planes[p.landmark], p.landmark));
  return c;
}

std::vector<IndexPair> AllPlanePairs(const FrameFeatures& frame, const LandmarkSet& map,
                                     int max_pairs) {
  std::vector<IndexPair> out;
  if (static_cast<int64_t>(frame.planes.size()) * static_cast<int64_t>(map.planes.size()) >
      max_pairs)
    return out;
  for (int m = 0; m < static_cast<int>(frame.planes.size()); ++m)
    for (int l = 0; l < static_cast<int>(map.planes.size()); ++l) out.push_back({m, l});
  return out;
}

// The rows of `ids` in a landmark set, through `index` (id -> row); `kind` names the landmark
// kind in the error for an id the set does not hold.
std::vector<int> RowsOf(const std::vector<LandmarkId>& ids,
                        const std::unordered_map<LandmarkId, int>& index, int64_t segment_id,
                        const char* kind) {
  std::vector<int> rows;
  rows.reserve(ids.size());
  for (LandmarkId id : ids) {
    const auto it = index.find(id);
    JR_CHECK(it != index.end(), "LandmarkSet.segments id ", segment_id, ": unknown ", kind, " id ",
             id);
    rows.push_back(it->second);
  }
  return rows;
}

}  // namespace

void FrameRegistrationOptions::Check() const {
  matcher.Check();
  projection.Check();
  predicted_planes.Check();
  JR_CHECK(max_unguided_plane_pairs >= 0,
           "FrameRegistrationOptions.max_unguided_plane_pairs must be >= 0, got ",
           max_unguided_plane_pairs);
  ransac.Check();
}

RegistrationResult RegisterMatches(const FrameFeatures& frame, const Intrinsics& camera,
                                   const LandmarkSet& map,
                                   const std::vector<DescriptorMatch>& point_matches,
                                   const std::vector<IndexPair>& plane_pairs,
                                   const RansacOptions& ransac, uint64_t seed) {
  Correspondences corrs = Build(frame, camera, map, point_matches, plane_pairs);
  RansacResult r = EstimatePoseRansac(corrs, ransac, seed);
  if (r.success && !frame.planes.empty() && !map.planes.empty()) {
    // Candidate plane pairs were guesses; associate planes again under the found pose with the
    // inlier thresholds and refine once more with them.
    Timer t;
    const std::vector<IndexPair> planes =
        MatchPlanes(frame.planes, map.planes, r.map_from_camera,
                    {ransac.plane_max_angle_deg, ransac.plane_max_offset_m});
    Correspondences again = corrs;
    again.planes.clear();
    for (const auto& p : planes)
      again.planes.push_back(MakePlaneCorrespondence(frame.planes[p.measurement], p.measurement,
                                                     map.planes[p.landmark], p.landmark));
    std::vector<char> pi, li;
    ClassifyInliers(again, r.map_from_camera, ransac, &pi, &li);
    const RefineResult ref = RefinePose(again, pi, li, r.map_from_camera, ransac.refine);
    if (ref.success) {
      const int n = ClassifyInliers(again, ref.map_from_camera, ransac, &pi, &li, &r.inlier_cost);
      const int matched = CountMatchedMeasurements(again);
      r.map_from_camera = ref.map_from_camera;
      r.point_inliers = pi;
      r.plane_inliers = li;
      r.num_inliers = n;
      r.num_matched = matched;
      r.inlier_ratio = matched > 0 ? static_cast<double>(n) / matched : 0.0;
      if (r.inlier_ratio < ransac.min_inlier_ratio || n < ransac.min_inliers) {
        r.success = false;
        r.reason = "inlier ratio after plane re-association below threshold";
      }
      corrs = std::move(again);
    }
    r.refine_ms += t.ElapsedMs();
  }
  return FromRansac(corrs, map, r);
}

RegistrationResult RegisterFrame(const FrameFeatures& frame, const Intrinsics& camera,
                                 const LandmarkSet& map, const FrameRegistrationOptions& options,
                                 uint64_t seed, const std::optional<Rigid3>& predicted,
                                 const DescriptorIndex* index) {
  options.Check();
  CheckFrame(frame);
  Timer total;
  std::vector<DescriptorMatch> point_matches;
  if (predicted && options.guided_when_predicted) {
    point_matches = MatchByProjection(frame, map, *predicted, camera, options.projection);
  } else if (!frame.points.empty() && !map.points.empty()) {
    if (index) {
      JR_CHECK(index->size() == map.descriptors.rows && index->dim() == map.descriptors.cols,
               "RegisterFrame: the descriptor index was not built from this landmark set");
      point_matches = index->Match(frame.descriptors);
    } else {
      point_matches = MatchDescriptors(frame.descriptors, map.descriptors, options.matcher);
    }
  }
  const std::vector<IndexPair> plane_pairs =
      predicted ? MatchPlanes(frame.planes, map.planes, *predicted, options.predicted_planes)
                : AllPlanePairs(frame, map, options.max_unguided_plane_pairs);
  const double matching_ms = total.ElapsedMs();
  RegistrationResult res =
      RegisterMatches(frame, camera, map, point_matches, plane_pairs, options.ransac, seed);
  res.timings.matching_ms = matching_ms;
  res.timings.total_ms = total.ElapsedMs();
  return res;
}

void SegmentRegistrationOptions::Check() const {
  JR_CHECK(top_k >= 1, "SegmentRegistrationOptions.top_k must be >= 1, got ", top_k);
  JR_CHECK(min_vlad_similarity >= -1.0 && min_vlad_similarity <= 1.0,
           "SegmentRegistrationOptions.min_vlad_similarity must be in [-1, 1], got ",
           min_vlad_similarity);
  JR_CHECK(min_segment_points >= 0, "SegmentRegistrationOptions.min_segment_points must be >= 0");
  JR_CHECK(max_refinements >= 1, "SegmentRegistrationOptions.max_refinements must be >= 1, got ",
           max_refinements);
  JR_CHECK(agreement_ratio > 0.0 && agreement_ratio <= 1.0,
           "SegmentRegistrationOptions.agreement_ratio must be in (0, 1], got ", agreement_ratio);
  segment_matcher.Check();
  segment_ransac.Check();
  projection.Check();
  predicted_planes.Check();
  final_ransac.Check();
}

SegmentRegistrationResult RegisterSegments(const FrameFeatures& frame, const Intrinsics& camera,
                                           const LandmarkSet& map,
                                           const SegmentRegistrationOptions& options,
                                           uint64_t seed) {
  options.Check();
  CheckFrame(frame);
  Timer total;
  SegmentRegistrationResult out;
  out.registration.reason = "no segment registered";
  std::unordered_map<LandmarkId, int> point_index, plane_index;
  for (int i = 0; i < static_cast<int>(map.points.size()); ++i) point_index[map.points[i].id] = i;
  for (int i = 0; i < static_cast<int>(map.planes.size()); ++i) plane_index[map.planes[i].id] = i;

  for (int s = 0; s < static_cast<int>(frame.segments.size()); ++s) {
    const Segment& fs = frame.segments[s];
    if (fs.vlad.empty() ||
        (static_cast<int>(fs.points.size()) < options.min_segment_points && fs.plane < 0))
      continue;
    Timer retrieval;
    std::vector<std::pair<double, int>> ranked;
    for (int k = 0; k < static_cast<int>(map.segments.size()); ++k) {
      const MapSegment& ms = map.segments[k];
      if (ms.vlad.size() != fs.vlad.size()) continue;
      double dot = 0.0;
      for (size_t i = 0; i < ms.vlad.size(); ++i)
        dot += static_cast<double>(fs.vlad[i]) * ms.vlad[i];
      if (dot >= options.min_vlad_similarity) ranked.emplace_back(-dot, k);
    }
    const size_t k_used = std::min<size_t>(options.top_k, ranked.size());
    std::partial_sort(ranked.begin(), ranked.begin() + k_used, ranked.end());
    out.retrieval_ms += retrieval.ElapsedMs();

    // The segment's measurements as a sub-frame.
    cv::Mat seg_desc(static_cast<int>(fs.points.size()), frame.descriptors.cols, CV_32F);
    for (size_t i = 0; i < fs.points.size(); ++i)
      frame.descriptors.row(fs.points[i]).copyTo(seg_desc.row(static_cast<int>(i)));
    // One attempt: the segment's points against the point landmarks in `lm_rows` and its plane
    // against the plane landmarks in `plane_rows` (rows of `map`).
    auto attempt = [&](int64_t map_segment, double similarity, const std::vector<int>& lm_rows,
                       const std::vector<int>& plane_rows) {
      Timer seg_timer;
      SegmentAttempt att;
      att.frame_segment = s;
      att.map_segment = map_segment;
      att.similarity = similarity;
      cv::Mat lm_desc(static_cast<int>(lm_rows.size()), map.descriptors.cols, CV_32F);
      for (size_t i = 0; i < lm_rows.size(); ++i)
        map.descriptors.row(lm_rows[i]).copyTo(lm_desc.row(static_cast<int>(i)));
      std::vector<DescriptorMatch> matches;
      if (!fs.points.empty() && !lm_rows.empty()) {
        matches = MatchDescriptors(seg_desc, lm_desc, options.segment_matcher);
        for (auto& m : matches) {
          m.query = fs.points[m.query];
          m.train = lm_rows[m.train];
        }
      }
      std::vector<IndexPair> planes;  // plane_rows is empty unless the segment has a plane
      for (int row : plane_rows) planes.push_back({fs.plane, row});
      const Correspondences corrs = Build(frame, camera, map, matches, planes);
      const RansacResult rr =
          EstimatePoseRansac(corrs, options.segment_ransac, DeriveSeed(seed, out.attempts.size()));
      const RegistrationResult reg = FromRansac(corrs, map, rr);
      att.success = reg.success;
      att.reason = reg.reason;
      att.map_from_camera = reg.map_from_camera;
      att.num_matched = reg.num_matched;
      att.num_inliers = reg.num_inliers;
      att.point_inliers = reg.point_inliers;
      att.plane_inliers = reg.plane_inliers;
      out.attempts.push_back(std::move(att));
      out.segment_ransac_ms += seg_timer.ElapsedMs();
    };
    std::vector<int> union_points, union_planes;
    for (size_t r = 0; r < k_used; ++r) {
      const MapSegment& ms = map.segments[ranked[r].second];
      const std::vector<int> lm_rows = RowsOf(ms.point_ids, point_index, ms.id, "point");
      // The plane landmarks are candidates only for a segment that has a plane.
      const std::vector<int> plane_rows =
          fs.plane >= 0 ? RowsOf(ms.plane_ids, plane_index, ms.id, "plane") : std::vector<int>{};
      attempt(ms.id, -ranked[r].first, lm_rows, plane_rows);
      if (options.union_of_top_k) {
        union_points.insert(union_points.end(), lm_rows.begin(), lm_rows.end());
        union_planes.insert(union_planes.end(), plane_rows.begin(), plane_rows.end());
      }
    }
    if (options.union_of_top_k && k_used > 1) {
      for (std::vector<int>* rows : {&union_points, &union_planes}) {
        std::sort(rows->begin(), rows->end());
        rows->erase(std::unique(rows->begin(), rows->end()), rows->end());
      }
      attempt(-1, -ranked[0].first, union_points, union_planes);
    }
  }

  // Prediction-based refinement from the best successful segment poses.
  std::vector<int> order;
  for (int a = 0; a < static_cast<int>(out.attempts.size()); ++a)
    if (out.attempts[a].success) order.push_back(a);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return out.attempts[a].num_inliers > out.attempts[b].num_inliers;
  });
  if (order.size() > static_cast<size_t>(options.max_refinements))
    order.resize(options.max_refinements);
  Timer refinement;
  for (size_t i = 0; i < order.size(); ++i) {
    const Rigid3& predicted = out.attempts[order[i]].map_from_camera;
    const auto points = MatchByProjection(frame, map, predicted, camera, options.projection);
    const auto planes = MatchPlanes(frame.planes, map.planes, predicted, options.predicted_planes);
    RegistrationResult reg = RegisterMatches(frame, camera, map, points, planes,
                                             options.final_ransac, DeriveSeed(seed, 1000003 + i));
    const bool better =
        reg.success &&
        (!out.registration.success || reg.num_inliers > out.registration.num_inliers ||
         (options.tie_break_by_cost && reg.num_inliers == out.registration.num_inliers &&
          reg.inlier_cost < out.registration.inlier_cost));
    if (better || (out.chosen_attempt < 0 && i + 1 == order.size() && !out.registration.success)) {
      out.registration = std::move(reg);
      out.chosen_attempt = order[i];
    }
  }
  out.refinement_ms = refinement.ElapsedMs();

  if (out.registration.success) {
    std::vector<std::pair<int, LandmarkId>> final_inliers;
    for (const auto& m : out.registration.point_inliers)
      final_inliers.emplace_back(m.measurement, m.landmark);
    std::sort(final_inliers.begin(), final_inliers.end());
    for (const SegmentAttempt& att : out.attempts) {
      if (!att.success || att.point_inliers.empty()) continue;
      int agree = 0;
      for (const auto& m : att.point_inliers)
        agree += std::binary_search(final_inliers.begin(), final_inliers.end(),
                                    std::make_pair(m.measurement, m.landmark));
      if (agree >= options.agreement_ratio * static_cast<double>(att.point_inliers.size()) &&
          std::find(out.matched_segments.begin(), out.matched_segments.end(), att.frame_segment) ==
              out.matched_segments.end())
        out.matched_segments.push_back(att.frame_segment);
    }
    std::sort(out.matched_segments.begin(), out.matched_segments.end());
  }
  out.total_ms = total.ElapsedMs();
  out.registration.timings.total_ms = out.total_ms;
  return out;
}

}  // namespace jr
