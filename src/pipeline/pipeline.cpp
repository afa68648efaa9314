#include "pipeline/pipeline.h"

#include <algorithm>
#include <future>
#include <numeric>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "core/error.h"
#include "core/log.h"
#include "core/rng.h"
#include "core/timer.h"
#include "frontend/frontend.h"
#include "geometry/align.h"
#include "mapping/photometric.h"
#include "pipeline/history.h"
#include "registration/matching.h"
#include "registration/plane_hypotheses.h"

namespace jr {

namespace {

constexpr uint16_t kNoLabel = 65535;

struct MapTrack {
  bool tracked_last = false;  // localised in the previous processed frame
  bool tracked_before_last = false;
  Rigid3 last_map_from_camera, before_last_map_from_camera;
  // Constant-velocity prediction of map_from_camera (the last pose when there is no velocity).
  std::optional<Rigid3> Predict() const {
    if (!tracked_last) return std::nullopt;
    if (!tracked_before_last) return last_map_from_camera;
    return last_map_from_camera * (before_last_map_from_camera.Inverse() * last_map_from_camera);
  }
  void Localised(const Rigid3& map_from_camera, int frame) {
    last_tracked_frame = frame;
    tracked_before_last = tracked_last;
    before_last_map_from_camera = last_map_from_camera;
    tracked_last = true;
    last_map_from_camera = map_from_camera;
  }
  void Lost() { tracked_before_last = tracked_last = false; }
  int keyframes_since_ba = 0;
  std::unique_ptr<AsyncBundleAdjuster> async;
  // Object maps: where the object stood in the static map before it moved, as
  // static_map_from_objectmap (the static landmarks it took over were made there). Set when the
  // map starts from a detected motion or from init.object_mask.
  std::optional<Rigid3> static_from_map_before_motion;
  int history_first_frame = -1;  // first frame of the static landmarks the object took over
  // The last frame in which the object was seen at its old place (before it moved).
  int history_last_frame = -1;
  // The static point landmarks it took over, as they were in the static map (where the object
  // stood): Pipeline::ObjectHistories refits static_from_map_before_motion to them at the end.
  std::vector<HistoryPoint> history_points;
  // The outliers whose shared motion detected it (the refit must agree with most of them).
  MotionEvidence detection_evidence;
  int last_tracked_frame = -1;  // last frame the map was localised in (-1: never)
};

// Frame-based registration with the candidate matches kept (detection needs the measurements
// that matched a static landmark, inliers or not).
// Whether landmark `id` of `landmarks` (a map's points() or planes()) exists and was created
// after `frame`, e.g. by the static map while an object map was lost.
template <typename Landmarks>
bool CreatedAfter(const Landmarks& landmarks, LandmarkId id, int frame) {
  const auto it = landmarks.find(id);
  return it != landmarks.end() && it->second.first_frame > frame;
}

struct MatchedRegistration {
  RegistrationResult reg;
  LandmarkSet set;
  std::vector<DescriptorMatch> matches;  // query = frame point, train = set.points index
};

std::vector<IndexPair> AllPlanePairs(const FrameFeatures& f, const LandmarkSet& set, int max) {
  std::vector<IndexPair> out;
  if (static_cast<long long>(f.planes.size()) * static_cast<long long>(set.planes.size()) > max) {
    return out;
  }
  for (int i = 0; i < static_cast<int>(f.planes.size()); ++i) {
    for (int j = 0; j < static_cast<int>(set.planes.size()); ++j) out.push_back({i, j});
  }
  return out;
}

// cache: the indices of earlier frames' landmark sets (DescriptorIndexCache); the matches are
// exactly those of a fresh index.
MatchedRegistration RegisterToMap(const FrameFeatures& f, const Intrinsics& cam, const Map& map,
                                  int last_n, const std::optional<Rigid3>& predicted,
                                  const FrameRegistrationOptions& o, uint64_t seed,
                                  DescriptorIndexCache* cache) {
  MatchedRegistration m;
  m.set = BuildLandmarkSet(map, last_n);
  if (!f.points.empty() && !m.set.points.empty()) {
    if (predicted && o.guided_when_predicted) {
      m.matches = MatchByProjection(f, m.set, *predicted, cam, o.projection);
    } else {
      m.matches = cache->Get(m.set.descriptors, o.matcher).Match(f.descriptors);
    }
  }
  const std::vector<IndexPair> plane_pairs =
      predicted ? MatchPlanes(f.planes, m.set.planes, *predicted, o.predicted_planes)
                : AllPlanePairs(f, m.set, o.max_unguided_plane_pairs);
  m.reg = RegisterMatches(f, cam, m.set, m.matches, plane_pairs, o.ransac, seed);
  return m;
}

// Every keyframe's descriptor of each landmark of `map`, from `source`, the map it was built from
// (RegistrationConfig::plane_verification_views).
ViewDescriptors KeyframeViews(const Map& source, const LandmarkSet& map) {
  ViewDescriptors views;
  std::unordered_map<LandmarkId, int> index;
  for (int i = 0; i < static_cast<int>(map.points.size()); ++i) index[map.points[i].id] = i;
  std::vector<cv::Mat> rows;
  for (const Keyframe& kf : source.keyframes()) {
    for (size_t j = 0; j < kf.point_landmark.size(); ++j) {
      const auto it = index.find(kf.point_landmark[j]);
      if (it == index.end()) continue;
      rows.push_back(kf.descriptors.row(static_cast<int>(j)));
      views.owner.push_back(it->second);
    }
  }
  if (!rows.empty()) cv::vconcat(rows, views.descriptors);
  return views;
}

// Whether frame `f` has a keypoint within detection.texture_twin_radius_px of `uv` whose
// descriptor is at most texture_twin_distance_factor times the distance of match `m` (a frame
// point to a landmark, row m.train of `landmark_descriptors`) from that landmark's descriptor.
bool HasTextureTwin(const FrameFeatures& f, const Eigen::Vector2d& uv,
                    const cv::Mat& landmark_descriptors, const DescriptorMatch& m,
                    const DetectionOptions& d) {
  const cv::Mat lm = landmark_descriptors.row(m.train);
  const double r2 = d.texture_twin_radius_px * d.texture_twin_radius_px;
  const double bound = d.texture_twin_distance_factor * m.distance;
  for (size_t k = 0; k < f.points.size(); ++k) {
    if (static_cast<int>(k) == m.query || (f.points[k].uv - uv).squaredNorm() > r2) continue;
    if (cv::norm(f.descriptors.row(static_cast<int>(k)), lm, cv::NORM_L2) <= bound) return true;
  }
  return false;
}

// A photometric score for the debug log: "NCC n over p pixels, contrast f / k", "(no verdict)"
// when it gave none, "no co-visible keyframe" when no keyframe saw the pixels.
std::string DescribePhotometric(const PhotometricScore& ps) {
  if (ps.keyframe < 0) return "no co-visible keyframe";
  return "NCC " + std::to_string(ps.ncc) + " over " + std::to_string(ps.pixels) +
         " pixels, contrast " + std::to_string(ps.frame_contrast) + " / " +
         std::to_string(ps.keyframe_contrast) + (ps.verdict() ? "" : " (no verdict)");
}

// Relocalisation of an object map under plane-triplet hypotheses (RegistrationConfig::
// plane_relocalisation): frame planes not in `static_planes` (the caller's choice of the static
// registration's plane inliers), matched to the map's plane landmarks; each hypothesis verified by
// matching by projection and RANSAC. Among the verified hypotheses within plane_hypothesis_min_lead
// inliers of the most, the one whose point inliers have the lowest median descriptor distance wins;
// unsuccessful result when none verifies. With plane_verification_views the matching also
// compares every keyframe's descriptor of a landmark (KeyframeViews of `source`, built only when
// there are hypotheses or plane pairs to match). With plane_pair_hypotheses, when no triplet
// hypothesis verified with `min_inliers` inliers (the caller's bar), plane-pair hypotheses are
// verified too and compete with the triplets that reached that bar.
RegistrationResult RegisterByPlaneHypotheses(const FrameFeatures& f, const Intrinsics& cam,
                                             const Map& source, const LandmarkSet& map,
                                             const std::unordered_set<int>& static_planes,
                                             const RegistrationConfig& o, int min_inliers,
                                             uint64_t seed, const cv::Mat& photo_image,
                                             const cv::Mat& depth, bool* photometric) {
  *photometric = false;
  RegistrationResult best;
  best.reason = "no plane hypothesis verified";
  const size_t min_planes = o.plane_pair_hypotheses ? 2 : 3;
  if (map.planes.size() < min_planes || map.points.empty() || f.planes.size() < min_planes) {
    return best;
  }
  std::vector<int> candidates;
  for (int i = 0; i < static_cast<int>(f.planes.size()); ++i) {
    if (!static_planes.count(i)) candidates.push_back(i);
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const PointLandmark& p : map.points) centroid += p.p_in_map;
  centroid /= static_cast<double>(map.points.size());
  const std::vector<PlaneHypothesis> hyps =
      PlaneTripletHypotheses(f.planes, candidates, map.planes, centroid, o.plane_hypotheses);
  const FrameRegistrationOptions& v = o.plane_verification;
  // The landmarks' descriptors with their keyframe views, built on first use: only frames with a
  // hypothesis (or plane pairs to match) pay for them.
  ViewDescriptors views;
  std::optional<LandmarkDescriptors> descriptors;
  auto landmark_descriptors = [&]() -> const LandmarkDescriptors& {
    if (!descriptors) {
      if (o.plane_verification_views) views = KeyframeViews(source, map);
      descriptors.emplace(map, views.owner.empty() ? nullptr : &views);
    }
    return *descriptors;
  };
  struct Verified {
    RegistrationResult reg;
    double median_distance;
    bool photometric = false;  // passed the photometric check (RegistrationConfig)
    double ncc = 0.0;
  };
  std::vector<Verified> verified;
  // A plane pair's pose counts only with min_inliers + plane_pair_extra_inliers inliers (weaker
  // evidence than a triplet's).
  const int extra = o.plane_pair_extra_inliers;
  auto verify = [&](const Rigid3& T, uint64_t s, const std::string& what, double cost,
                    bool is_pair) {
    const std::vector<DescriptorMatch> matches =
        MatchByProjection(f, landmark_descriptors(), T, cam, v.projection);
    const std::vector<IndexPair> planes = MatchPlanes(f.planes, map.planes, T, v.predicted_planes);
    RegistrationResult r = RegisterMatches(f, cam, map, matches, planes, v.ransac, s);
    // Median descriptor distance of the point inliers: the texture decides what the planes'
    // symmetry cannot.
    std::unordered_map<int, float> by_query;
    for (const DescriptorMatch& m : matches) by_query[m.query] = m.distance;
    std::vector<float> dist;
    for (const MeasurementLandmark& m : r.point_inliers) dist.push_back(by_query[m.measurement]);
    double median = std::numeric_limits<double>::infinity();
    if (!dist.empty()) {
      std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
      median = dist[dist.size() / 2];
    }
    // The photometric check (RegistrationConfig::photometric_verification): the pixels of the
    // frame planes associated with the map's planes under the pose, as RegisterMatches
    // re-associates them.
    bool photo_ok = false;
    PhotometricScore ps;
    if (!photo_image.empty() && r.num_inliers >= o.photometric_min_inliers) {
      std::vector<int> segments;
      for (const IndexPair& p :
           MatchPlanes(f.planes, map.planes, r.map_from_camera,
                       {v.ransac.plane_max_angle_deg, v.ransac.plane_max_offset_m})) {
        const int sg = f.planes[static_cast<size_t>(p.measurement)].segment;
        if (sg >= 0) segments.push_back(sg);
      }
      ps = ScorePhotometric(photo_image, depth, f.segment_labels, segments, cam, r.map_from_camera,
                            source, o.photometric);
      // A pair's pose (one point fixes its slide) passes with min_inliers: the check stands in
      // for the pairs' extra inliers only. A triplet's passes with photometric_min_inliers.
      const int needed =
          is_pair ? std::max(min_inliers, o.photometric_min_inliers) : o.photometric_min_inliers;
      if (ps.Agrees(o.photometric_min_ncc) && r.num_inliers >= needed) {
        photo_ok = true;
        r.success = true;
        r.reason.clear();
      } else if (ps.verdict() && !ps.Agrees(o.photometric_min_ncc)) {
        r.success = false;
        r.reason = ps.keyframe_textured ? "photometric NCC " + std::to_string(ps.ncc) + " below " +
                                              std::to_string(o.photometric_min_ncc)
                                        : std::string("photometric: no texture in the keyframe");
      }
    }
    if (r.success && is_pair && !photo_ok && r.num_inliers < min_inliers + extra) {
      r.success = false;
      r.reason = "fewer than " + std::to_string(min_inliers + extra) + " inliers for a plane pair";
    }
    LogDebug("  ", what, " (cost ", cost, "): ", r.success ? "ok" : r.reason, " (", r.num_matched,
             " matched, ", r.num_inliers, " inliers, median descriptor distance ", median,
             ps.keyframe >= 0 ? ", photometric " + DescribePhotometric(ps) : std::string(), ")");
    if (r.success) verified.push_back({std::move(r), median, photo_ok, ps.ncc});
  };
  for (size_t h = 0; h < hyps.size(); ++h) {
    verify(hyps[h].map_from_camera, seed + h, "plane hypothesis " + std::to_string(h), hyps[h].cost,
           false);
  }
  // Pairs only when no triplet verified with the inliers the caller needs.
  bool enough = false;
  for (const Verified& x : verified) {
    enough = enough || x.reg.num_inliers >= min_inliers || x.photometric;
  }
  if (!enough && o.plane_pair_hypotheses) {
    // Triplets below the caller's bar would be rejected by it: they must not outrank a pair.
    std::erase_if(verified, [&](const Verified& x) {
      return x.reg.num_inliers < min_inliers && !x.photometric;
    });
    const std::vector<PlanePair> pairs =
        PlanePairCandidates(f.planes, candidates, map.planes, o.plane_hypotheses, o.plane_pair_max);
    // The 3D points of each frame plane's segment.
    std::unordered_map<int, const std::vector<int>*> plane_points;
    for (const Segment& sg : f.segments) {
      if (sg.kind == Segment::Kind::kPlane && sg.plane >= 0) plane_points[sg.plane] = &sg.points;
    }
    // Each frame point's plane_pair_nearest nearest landmarks, a landmark's distance being that
    // of the nearest of its descriptors (computed once per point): after a turn the right
    // landmark is often not the nearest.
    std::unordered_map<int, std::vector<DescriptorMatch>> nearest;
    const int num_nearest = o.plane_pair_nearest;
    auto nearest_of = [&](int q) -> const std::vector<DescriptorMatch>& {
      auto it = nearest.find(q);
      if (it != nearest.end()) return it->second;
      const float* d = f.descriptors.ptr<float>(q);
      const LandmarkDescriptors& ld = landmark_descriptors();
      std::vector<float> dist(map.points.size());
      for (int l = 0; l < static_cast<int>(map.points.size()); ++l) {
        dist[static_cast<size_t>(l)] = ld.SquaredDistance(d, l);
      }
      std::vector<int> order(map.points.size());
      std::iota(order.begin(), order.end(), 0);
      const size_t keep = std::min(order.size(), static_cast<size_t>(num_nearest));
      std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep),
                        order.end(), [&](int x, int y) {
                          const float dx = dist[static_cast<size_t>(x)];
                          const float dy = dist[static_cast<size_t>(y)];
                          return dx != dy ? dx < dy : x < y;
                        });
      std::vector<DescriptorMatch> out;
      for (size_t j = 0; j < keep; ++j) {
        const int l = order[j];
        out.push_back({q, l, std::sqrt(dist[static_cast<size_t>(l)])});
      }
      return nearest.emplace(q, std::move(out)).first->second;
    };
    const RansacOptions& ro = v.ransac;
    for (size_t k = 0; k < pairs.size(); ++k) {
      const PlanePair& pp = pairs[k];
      Plane3 pc[2], pm[2];
      std::vector<int> queries;  // the two planes' 3D points
      for (int q = 0; q < 2; ++q) {
        const PlaneMeasurement& fp = f.planes[static_cast<size_t>(pp.frame_planes[q])];
        const PlaneLandmark& lp = map.planes[static_cast<size_t>(pp.landmarks[q])];
        pc[q] = {fp.normal, fp.d};
        pm[q] = {lp.normal, lp.d};
        const auto it = plane_points.find(pp.frame_planes[q]);
        if (it == plane_points.end()) continue;
        for (int i : *it->second) {
          if (f.points[static_cast<size_t>(i)].has_depth) queries.push_back(i);
        }
      }
      if (static_cast<int>(queries.size()) < o.plane_pair_min_support) continue;
      // Every tentative match fixes a pose (the rotation is the pair's; the translation moves
      // along the planes' intersection). A pose's support: the frame points that agree with it by
      // any of their nearest landmarks (the nearest agreeing one counting). The
      // plane_pair_poses best distinct poses are verified: most support first, then the smaller
      // summed descriptor distance of the agreeing matches, then the first.
      struct Candidate {
        Rigid3 pose;
        int support;
        double distance;
      };
      std::vector<Candidate> poses;
      for (int qi : queries) {
        for (const DescriptorMatch& m : nearest_of(qi)) {
          const std::optional<Rigid3> T = Solve1Point2Planes(
              f.points[static_cast<size_t>(m.query)].p_in_camera,
              map.points[static_cast<size_t>(m.train)].p_in_map, pc, pm, ro.degeneracy);
          if (!T) continue;
          int support = 0;
          double distance = 0.0;
          for (int qj : queries) {
            const PointMeasurement& pt = f.points[static_cast<size_t>(qj)];
            const double sigma = std::max(ro.min_sigma_m, ro.sigma_z_multiplier * pt.sigma_z);
            const Eigen::Vector3d x = (*T) * pt.p_in_camera;
            for (const DescriptorMatch& n : nearest_of(qj)) {  // nearest first
              if ((x - map.points[static_cast<size_t>(n.train)].p_in_map).norm() < sigma) {
                ++support;
                distance += n.distance;
                break;
              }
            }
          }
          if (support >= o.plane_pair_min_support) poses.push_back({*T, support, distance});
        }
      }
      std::stable_sort(poses.begin(), poses.end(), [](const Candidate& x, const Candidate& y) {
        return x.support != y.support ? x.support > y.support : x.distance < y.distance;
      });
      std::vector<const Candidate*> chosen;
      for (const Candidate& c : poses) {
        if (static_cast<int>(chosen.size()) >= o.plane_pair_poses) break;
        // As for the triplets: the map's centroid behind both planes and near their centroids.
        const Eigen::Vector3d centre = c.pose.Inverse() * centroid;
        bool near = true;
        for (int q = 0; q < 2 && near; ++q) {
          const PlaneMeasurement& fp = f.planes[static_cast<size_t>(pp.frame_planes[q])];
          near = CentroidFitsFace(fp, centre, o.plane_hypotheses);
        }
        if (!near) continue;
        bool distinct = true;
        for (const Candidate* g : chosen) {
          distinct = distinct && (g->pose.translation - c.pose.translation).norm() >=
                                     o.plane_hypotheses.distinct_translation_m;
        }
        if (distinct) chosen.push_back(&c);
      }
      for (size_t j = 0; j < chosen.size(); ++j) {
        verify(chosen[j]->pose, seed + 1000 + 16 * k + j,
               "plane pair " + std::to_string(k) + " pose " + std::to_string(j) + " (support " +
                   std::to_string(chosen[j]->support) + " of " + std::to_string(queries.size()) +
                   ")",
               pp.angle_mismatch_deg, true);
      }
    }
  }
  // Of the hypotheses within plane_hypothesis_min_lead inliers of the most, the first (cheapest)
  // one whose point inliers match best (lowest median descriptor distance) wins; with a lead of
  // 0, the first with the most inliers.
  // A photometrically verified pose wins over every other: the one with the highest NCC.
  Verified* win = nullptr;
  for (Verified& x : verified) {
    if (x.photometric && (!win || x.ncc > win->ncc)) win = &x;
  }
  if (win) {
    *photometric = true;
    return std::move(win->reg);
  }
  int most = 0;
  for (const Verified& x : verified) most = std::max(most, x.reg.num_inliers);
  for (Verified& x : verified) {
    if (most - x.reg.num_inliers > o.plane_hypothesis_min_lead) continue;
    if (!win || (o.plane_hypothesis_min_lead > 0 && x.median_distance < win->median_distance)) {
      win = &x;
    }
  }
  if (win) best = std::move(win->reg);
  return best;
}

// The point and plane landmarks of `map` among the given ids, with those of the keyframe segments
// of which at least `fraction` of the point landmarks are among the given points.
// RemoveWithSegments removes them and returns their numbers.
std::pair<std::set<LandmarkId>, std::set<LandmarkId>> WithSegments(
    const Map& map, const std::vector<LandmarkId>& point_ids,
    const std::vector<LandmarkId>& plane_ids, double fraction) {
  const std::set<LandmarkId> gone(point_ids.begin(), point_ids.end());
  std::set<LandmarkId> points = gone, planes(plane_ids.begin(), plane_ids.end());
  for (const Keyframe& kf : map.keyframes()) {
    for (const KeyframeSegment& ks : kf.segments) {
      if (ks.point_ids.empty()) continue;
      int n = 0;
      for (LandmarkId l : ks.point_ids) n += gone.count(l) > 0;
      if (n >= fraction * static_cast<double>(ks.point_ids.size())) {
        points.insert(ks.point_ids.begin(), ks.point_ids.end());
        planes.insert(ks.plane_ids.begin(), ks.plane_ids.end());
      }
    }
  }
  std::erase_if(points, [&](LandmarkId l) { return !map.points().count(l); });
  std::erase_if(planes, [&](LandmarkId l) { return !map.planes().count(l); });
  return {points, planes};
}

std::pair<size_t, size_t> RemoveWithSegments(Map* map, const std::vector<LandmarkId>& point_ids,
                                             const std::vector<LandmarkId>& plane_ids,
                                             double fraction) {
  const auto [points, planes] = WithSegments(*map, point_ids, plane_ids, fraction);
  map->RemovePoints(std::vector<LandmarkId>(points.begin(), points.end()));
  map->RemovePlanes(std::vector<LandmarkId>(planes.begin(), planes.end()));
  return {points.size(), planes.size()};
}

}  // namespace

std::vector<LandmarkId> ObjectPlaneLandmarks(const FrameFeatures& frame, const Map& static_map,
                                             const std::vector<PlaneLandmark>& local_planes,
                                             const std::vector<MeasurementLandmark>& plane_inliers,
                                             const std::vector<int>& plane_map,
                                             const ObjectPlaneEvidence& object,
                                             const PlaneMatchOptions& inlier,
                                             const DetectionOptions& d) {
  const std::vector<int>& members = object.member_planes;
  std::set<LandmarkId> inlier_of_member, static_seen;
  for (const MeasurementLandmark& m : plane_inliers) {
    if (std::find(members.begin(), members.end(), m.measurement) != members.end()) {
      inlier_of_member.insert(m.landmark);
    } else if (plane_map[static_cast<size_t>(m.measurement)] == 0) {
      static_seen.insert(m.landmark);
    }
  }
  std::set<LandmarkId> out;
  for (const Keyframe& kf : static_map.keyframes()) {
    for (const KeyframeSegment& ks : kf.segments) {
      int n = 0;
      for (LandmarkId l : ks.point_ids) n += object.matched_points.count(l) > 0;
      if (n < d.min_plane_evidence) continue;
      for (LandmarkId l : ks.plane_ids) {
        if (inlier_of_member.count(l)) out.insert(l);
      }
    }
  }
  if (object.static_from_camera_before && !object.group_planes.empty()) {
    const Rigid3& before = *object.static_from_camera_before;
    std::vector<PlaneMeasurement> mine;
    for (int p : object.group_planes) mine.push_back(frame.planes[static_cast<size_t>(p)]);
    for (const IndexPair& pp : MatchPlanes(mine, local_planes, before, inlier)) {
      const LandmarkId l = local_planes[static_cast<size_t>(pp.landmark)].id;
      if (static_seen.count(l) || out.count(l)) continue;
      const Eigen::Vector3d old_place = before * mine[static_cast<size_t>(pp.measurement)].centroid;
      bool near = false;
      for (const Keyframe& kf : static_map.keyframes()) {
        for (size_t q = 0; q < kf.planes.size() && !near; ++q) {
          near = kf.plane_landmark[q] == l &&
                 (kf.map_from_camera * kf.planes[q].centroid - old_place).norm() <=
                     d.plane_centroid_distance_m;
        }
      }
      if (near) out.insert(l);
    }
  }
  return {out.begin(), out.end()};
}

namespace {

bool PosesAgree(const Rigid3& a, const Rigid3& b, double max_t, double max_rot_deg) {
  const Rigid3 d = a.Inverse() * b;
  return d.translation.norm() <= max_t && RotationAngle(d) * 180.0 / M_PI <= max_rot_deg;
}

// The fused registration of one object map (paper: segment-based first, frame-based second).
struct ObjectRegistration {
  bool success = false;
  Rigid3 map_from_camera;
  std::vector<MeasurementLandmark> point_inliers, plane_inliers;
  std::vector<int> matched_segments;
  int num_inliers = 0;
  bool by_segments = false;
  bool by_planes = false;       // relocalised under a plane-triplet hypothesis
  bool by_photometric = false;  // a frame-based pose below min_object_inliers the check passed
};

ObjectRegistration FuseObjectRegistrations(const RegistrationResult& frame_reg,
                                           const SegmentRegistrationResult& seg,
                                           const RegistrationConfig& o, int min_inliers) {
  ObjectRegistration r;
  const RegistrationResult& s = seg.registration;
  const bool seg_ok = s.success && s.num_inliers >= min_inliers;
  const bool frame_ok = frame_reg.success && frame_reg.num_inliers >= min_inliers;
  if (!seg_ok && !frame_ok) return r;
  r.success = true;
  const RegistrationResult& first = seg_ok ? s : frame_reg;
  r.by_segments = seg_ok;
  r.map_from_camera = first.map_from_camera;
  r.point_inliers = first.point_inliers;
  r.plane_inliers = first.plane_inliers;
  if (seg_ok) r.matched_segments = seg.matched_segments;
  // Inliers of the other registration join when both poses agree; a measurement keeps the
  // landmark the segment-based registration gave it.
  if (seg_ok && frame_ok &&
      PosesAgree(s.map_from_camera, frame_reg.map_from_camera, o.fuse_max_translation_m,
                 o.fuse_max_rotation_deg)) {
    std::unordered_set<int> have_p, have_pl;
    std::unordered_set<LandmarkId> used_p, used_pl;
    for (const auto& m : r.point_inliers) have_p.insert(m.measurement), used_p.insert(m.landmark);
    for (const auto& m : r.plane_inliers) have_pl.insert(m.measurement), used_pl.insert(m.landmark);
    for (const auto& m : frame_reg.point_inliers) {
      if (!have_p.count(m.measurement) && !used_p.count(m.landmark)) r.point_inliers.push_back(m);
    }
    for (const auto& m : frame_reg.plane_inliers) {
      if (!have_pl.count(m.measurement) && !used_pl.count(m.landmark)) r.plane_inliers.push_back(m);
    }
  }
  r.num_inliers = static_cast<int>(r.point_inliers.size() + r.plane_inliers.size());
  return r;
}

// Pairs of segments (a < b) touching in the image (4-neighbours) with depths within the
// depth-discontinuity bound, and the number of such pixel pairs.
std::map<std::pair<int, int>, int> SegmentAdjacency(const cv::Mat& labels, const cv::Mat& depth) {
  std::map<std::pair<int, int>, int> adj;
  const bool has_depth = !depth.empty() && depth.size() == labels.size();
  auto near = [&](int v0, int u0, int v1, int u1) {
    if (!has_depth) return true;
    const float z0 = depth.at<float>(v0, u0), z1 = depth.at<float>(v1, u1);
    if (!(z0 > 0) || !(z1 > 0)) return false;
    return std::abs(z0 - z1) < 4.0 * DepthSigma(z0) + 0.02 * z0;
  };
  for (int v = 0; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) {
      const int a = labels.at<int>(v, u);
      if (a < 0) continue;
      // Segments are separated by a thin band of unlabelled pixels at depth edges: look up to
      // 2 px away.
      for (int step = 1; step <= 2; ++step) {
        if (u + step < labels.cols) {
          const int b = labels.at<int>(v, u + step);
          if (b >= 0 && b != a && near(v, u, v, u + step)) ++adj[{std::min(a, b), std::max(a, b)}];
        }
        if (v + step < labels.rows) {
          const int b = labels.at<int>(v + step, u);
          if (b >= 0 && b != a && near(v, u, v + step, u)) ++adj[{std::min(a, b), std::max(a, b)}];
        }
      }
    }
  }
  return adj;
}

// Fixed-point growth over segment adjacency (SegmentAdjacency): a segment without an owner
// (`owner` < 0) touching a segment of owner g over at least d.min_adjacent_pixels pixel pairs
// joins g when it holds at most d.max_adjacent_static_inliers static inliers, is not larger than
// d.max_adjacent_size_ratio times g's pixels so far, and accept(segment, g) holds (a large or far
// neighbour is the support: table, floor); g's pixels grow by it and joined(segment, g) is
// called. Repeated until nothing changes.
template <class Accept, class Joined>
void GrowOverAdjacency(const std::map<std::pair<int, int>, int>& adjacency,
                       const std::vector<Segment>& segments,
                       const std::vector<int>& static_inliers_of_segment, const DetectionOptions& d,
                       std::vector<int>* owner, std::map<int, double>* pixels, Accept accept,
                       Joined joined) {
  bool grew = true;
  while (grew) {
    grew = false;
    for (const auto& [ab, n] : adjacency) {
      if (n < d.min_adjacent_pixels) continue;
      for (int side = 0; side < 2; ++side) {
        const size_t from = static_cast<size_t>(side ? ab.second : ab.first);
        const size_t to = static_cast<size_t>(side ? ab.first : ab.second);
        const int g = (*owner)[from];
        if (g < 0 || (*owner)[to] >= 0 ||
            static_inliers_of_segment[to] > d.max_adjacent_static_inliers ||
            segments[to].pixel_count > d.max_adjacent_size_ratio * (*pixels)[g] ||
            !accept(static_cast<int>(to), g)) {
          continue;
        }
        (*owner)[to] = g;
        (*pixels)[g] += segments[to].pixel_count;
        grew = true;
        joined(static_cast<int>(to), g);
      }
    }
  }
}

// v[i] of v in sorted order (v is reordered); v must not be empty and i < v.size().
double NthValue(std::vector<double>& v, size_t i) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(i), v.end());
  return v[i];
}
double Median(std::vector<double> v) { return NthValue(v, v.size() / 2); }

}  // namespace

void SplitMixedSegment(const FrameFeatures& f, const Segment& seg, int m,
                       const std::unordered_set<int>& static_inlier,
                       const std::unordered_set<int>& object_inlier,
                       const std::vector<Eigen::Vector3d>& object_points,
                       const std::vector<Eigen::Vector3d>& inlier_points, double radius,
                       int min_claims, Classification* cls) {
  auto nearest = [](const std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& q) {
    double best = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& p : v) best = std::min(best, (p - q).squaredNorm());
    return best;
  };
  const double r2 = radius * radius;
  std::vector<Eigen::Vector3d> clear_static;  // static inliers no object point is near
  std::unordered_set<int> clear_static_ids;
  int claims = 0;
  for (int pt : seg.points) {
    const PointMeasurement& pm = f.points[static_cast<size_t>(pt)];
    claims += cls->point_map[static_cast<size_t>(pt)] == m && object_inlier.count(pt);
    if (pm.has_depth && static_inlier.count(pt) && nearest(object_points, pm.p_in_camera) > r2) {
      clear_static.push_back(pm.p_in_camera);
      clear_static_ids.insert(pt);
    }
  }
  if (claims < min_claims) return;
  for (int pt : seg.points) {
    const PointMeasurement& pm = f.points[static_cast<size_t>(pt)];
    int& label = cls->point_map[static_cast<size_t>(pt)];
    if ((label != 0 && label != m) || (label == m && object_inlier.count(pt))) continue;
    if (static_inlier.count(pt)) {
      if (clear_static_ids.count(pt)) label = 0;  // the matched segment gave it to m
      continue;  // near an object point too: the object may stand still, keep the label
    }
    if (!pm.has_depth) continue;
    const double to_static = nearest(clear_static, pm.p_in_camera);
    const double to_inlier = nearest(inlier_points, pm.p_in_camera);
    if (label == m) {
      label = to_static < to_inlier ? 0 : m;  // from a matched segment
    } else {
      label = to_inlier <= r2 && to_inlier < to_static ? m : 0;
    }
  }
}

namespace {

// Beyond the paper, right after Algorithm 1: the parts of tracked objects that their
// registrations did not reach (new faces, untextured parts, points that failed the inlier test).
// Needs the static registration: a segment holding more than max_adjacent_static_inliers static
// inliers is background. Both rules act only within an object's extent in this frame (the median
// of its landmarks in the camera; radius the 90th percentile of their distances to it plus
// object_extent_margin_m), since newly seen background has no static landmark either:
//   - whole segments: a segment of which an object claimed at least min_claimed_fraction of the
//     points, or whose plane (not a static plane inlier) and at least whole_plane_min_points
//     points it claimed (whole_claimed_planes), goes to that object whole;
//   - adjacency: a segment touching a claimed one without a depth jump (min_adjacent_pixels),
//     and not larger than max_adjacent_size_ratio times the object's claimed pixels, joins it;
//     repeated until nothing changes;
//   - mixed segments (min_mixed_claims): a segment holding both an object's inliers and static
//     inliers is decided point by point against this frame's object inliers
//     (SplitMixedSegment).
// `static_inlier` / `static_plane_inlier`: the static registration's point / plane inliers
// (measurement indices), and
// `inliers_of_segment` their count per segment. `adjacency` caches SegmentAdjacency for the
// detection that follows.
void ExtendObjectClaims(const FrameFeatures& f, const cv::Mat& depth,
                        const std::unordered_set<int>& static_inlier,
                        const std::unordered_set<int>& static_plane_inlier,
                        const std::vector<int>& inliers_of_segment,
                        const std::vector<ObjectRegistration>& oregs, const std::vector<Map>& maps,
                        const DetectionOptions& d,
                        std::optional<std::map<std::pair<int, int>, int>>* adjacency,
                        Classification* cls) {
  std::vector<int> seg_map(f.segments.size(), -1);
  bool any_object = false;
  for (size_t i = 0; i < f.points.size(); ++i) {
    const int sg = f.points[i].segment;
    if (sg >= 0 && cls->point_map[i] > 0) {
      seg_map[static_cast<size_t>(sg)] = cls->point_map[i];
      any_object = true;
    }
  }
  if (!any_object) return;
  std::map<int, double> object_pixels;  // per object map: pixels of its claimed segments
  for (size_t sg = 0; sg < f.segments.size(); ++sg) {
    if (seg_map[sg] > 0) object_pixels[seg_map[sg]] += f.segments[sg].pixel_count;
  }
  std::map<int, std::pair<Eigen::Vector3d, double>> extent;  // per object map: centre, radius
  std::map<int, std::vector<Eigen::Vector3d>> in_camera;     // per object map: its landmarks
  for (size_t k = 1; k < oregs.size(); ++k) {
    if (!oregs[k].success || maps[k].points().empty()) continue;
    const Rigid3 camera_from_map = oregs[k].map_from_camera.Inverse();
    std::vector<Eigen::Vector3d> q;
    for (const auto& [id, p] : maps[k].points()) q.push_back(camera_from_map * p.p_in_map);
    Eigen::Vector3d c;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> x;
      for (const Eigen::Vector3d& v : q) x.push_back(v[a]);
      c[a] = Median(std::move(x));
    }
    std::vector<double> r;
    for (const Eigen::Vector3d& v : q) r.push_back((v - c).norm());
    const size_t i90 = (r.size() * 9) / 10;
    extent[static_cast<int>(k)] = {c, NthValue(r, i90) + d.object_extent_margin_m};
    in_camera[static_cast<int>(k)] = std::move(q);
  }
  // Whether a segment's 3D points lie (median) within map m's extent.
  auto near_object = [&](const Segment& seg, int m) {
    auto e = extent.find(m);
    if (e == extent.end()) return false;
    std::vector<double> dist;
    for (int pt : seg.points) {
      const PointMeasurement& pm = f.points[static_cast<size_t>(pt)];
      if (pm.has_depth) dist.push_back((pm.p_in_camera - e->second.first).norm());
    }
    if (dist.empty()) return true;  // nothing to judge by (an untextured face)
    return Median(std::move(dist)) <= e->second.second;
  };
  auto assign = [&](const Segment& seg, int m) {
    for (int pt : seg.points) cls->point_map[static_cast<size_t>(pt)] = m;
    if (seg.plane >= 0) cls->plane_map[static_cast<size_t>(seg.plane)] = m;
  };
  for (size_t sg = 0; sg < f.segments.size(); ++sg) {
    if (seg_map[sg] <= 0 || inliers_of_segment[sg] > d.max_adjacent_static_inliers) continue;
    const Segment& seg = f.segments[sg];
    int claimed = 0;
    for (int pt : seg.points) claimed += cls->point_map[static_cast<size_t>(pt)] == seg_map[sg];
    // A plane segment whose plane the object claimed too, with some of its points, is that
    // object's face (one rigid surface).
    const bool face = d.whole_claimed_planes && seg.plane >= 0 &&
                      cls->plane_map[static_cast<size_t>(seg.plane)] == seg_map[sg] &&
                      !static_plane_inlier.count(seg.plane) && claimed >= d.whole_plane_min_points;
    if (!face && claimed < d.min_claimed_fraction * static_cast<double>(seg.points.size())) {
      continue;
    }
    if (!near_object(seg, seg_map[sg])) continue;
    assign(seg, seg_map[sg]);
  }
  if (d.min_mixed_claims > 0) {
    struct ObjectInliers {
      std::unordered_set<int> ids;          // measurement indices of map m's point inliers
      std::vector<Eigen::Vector3d> points;  // their 3D points in the camera
    };
    std::map<int, ObjectInliers>
        object_inliers;  // per object map, built at its first mixed segment
    for (size_t sg = 0; sg < f.segments.size(); ++sg) {
      const int m = seg_map[sg];
      if (m <= 0 || inliers_of_segment[sg] <= d.max_adjacent_static_inliers) continue;
      if (!extent.count(m)) continue;  // not localised in this frame
      auto [it, fresh] = object_inliers.try_emplace(m);
      if (fresh) {
        for (const MeasurementLandmark& ml : oregs[static_cast<size_t>(m)].point_inliers) {
          it->second.ids.insert(ml.measurement);
          const PointMeasurement& pm = f.points[static_cast<size_t>(ml.measurement)];
          if (pm.has_depth) it->second.points.push_back(pm.p_in_camera);
        }
      }
      SplitMixedSegment(f, f.segments[sg], m, static_inlier, it->second.ids, in_camera[m],
                        it->second.points, d.mixed_inlier_radius_m, d.min_mixed_claims, cls);
    }
  }
  if (!*adjacency) *adjacency = SegmentAdjacency(f.segment_labels, depth);
  GrowOverAdjacency(
      **adjacency, f.segments, inliers_of_segment, d, &seg_map, &object_pixels,
      [&](int sg, int m) { return near_object(f.segments[static_cast<size_t>(sg)], m); },
      [&](int sg, int m) { assign(f.segments[static_cast<size_t>(sg)], m); });
}

// Rigid b_from_a of point pairs with outliers: fit all, keep pairs within 2 tol, refit.
Alignment RobustMotion(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                       double tol) {
  Alignment al = AlignUmeyama(a, b, false);
  for (int round = 0; round < 2 && al.success; ++round) {
    std::vector<Eigen::Vector3d> ka, kb;
    for (size_t i = 0; i < a.size(); ++i) {
      if ((al.b_from_a * a[i] - b[i]).norm() < 2.0 * tol * (2 - round)) {
        ka.push_back(a[i]);
        kb.push_back(b[i]);
      }
    }
    if (ka.size() < 3 || ka.size() == a.size()) break;
    al = AlignUmeyama(ka, kb, false);
  }
  return al;
}

// Copies of the static map's point landmarks among `ids` (HistoryPoint; those with a descriptor),
// appended to *out.
void CopyHistoryPoints(const Map& static_map, const std::set<LandmarkId>& ids,
                       std::vector<HistoryPoint>* out) {
  for (LandmarkId l : ids) {
    const auto it = static_map.points().find(l);
    if (it != static_map.points().end() && !it->second.descriptor.empty()) {
      out->push_back({it->second.p_in_map, it->second.descriptor, l, it->second.first_frame});
    }
  }
}

}  // namespace

Classification ClassifyMeasurements(const FrameFeatures& f, bool static_ok,
                                    const std::vector<ObjectClaims>& objects) {
  Classification c;
  const int unclaimed = static_ok ? 0 : -1;
  c.point_map.assign(f.points.size(), unclaimed);
  c.plane_map.assign(f.planes.size(), unclaimed);
  // Strength of a claim: (level, inliers): a matched segment beats an inlier (Algorithm 1,
  // lines 15-17 before 19-20); among object maps at the same level more inliers win.
  std::vector<std::pair<int, int>> point_best(f.points.size(), {0, 0});
  std::vector<std::pair<int, int>> plane_best(f.planes.size(), {0, 0});
  auto claim = [](std::pair<int, int>& best, int& label, int level, int inliers, MapId map) {
    const std::pair<int, int> s{level, inliers};
    if (s > best) {
      best = s;
      label = map;
    }
  };
  for (const ObjectClaims& o : objects) {
    if (!o.success) continue;
    const std::set<int> matched(o.matched_segments.begin(), o.matched_segments.end());
    for (size_t i = 0; i < f.points.size(); ++i) {
      const int s = f.points[i].segment;
      if (s >= 0 && matched.count(s)) claim(point_best[i], c.point_map[i], 2, o.num_inliers, o.map);
    }
    for (size_t i = 0; i < f.planes.size(); ++i) {
      const int s = f.planes[i].segment;
      if (s >= 0 && matched.count(s)) claim(plane_best[i], c.plane_map[i], 2, o.num_inliers, o.map);
    }
    for (int i : o.point_inliers) {
      if (i >= 0 && i < static_cast<int>(f.points.size())) {
        claim(point_best[static_cast<size_t>(i)], c.point_map[static_cast<size_t>(i)], 1,
              o.num_inliers, o.map);
      }
    }
    for (int i : o.plane_inliers) {
      if (i >= 0 && i < static_cast<int>(f.planes.size())) {
        claim(plane_best[static_cast<size_t>(i)], c.plane_map[static_cast<size_t>(i)], 1,
              o.num_inliers, o.map);
      }
    }
  }
  return c;
}

// A frame's images and front-end result, computed on the calling thread or on the prefetch
// worker (ProcessFrame with a next frame).
struct Extracted {
  FrameImages images;
  FrontendResult fr;
  double frontend_ms = 0.0;
};

struct Pipeline::Impl {
  PipelineOptions o;
  Intrinsics cam;
  const Vocabulary* vocab = nullptr;
  uint64_t seed = 0;
  cv::Mat init_mask;
  std::vector<MapTrack> tracks;
  int evidence = 0;  // consecutive frames with a detection candidate, up to the last frame
  // The static landmarks behind the moving outliers of the last frame's detection candidates
  // (detection.weak_candidate_outliers); taken by the next frame, so empty unless detection
  // ran in the frame just before.
  std::unordered_set<LandmarkId> last_candidate_landmarks;
  // The matched static landmarks of the segments held back from the static map in the last
  // frame, with the frames in a row they were held back (detection.hold_back_frames); taken by
  // the next frame like the above.
  std::unordered_map<LandmarkId, int> last_held_landmarks;
  // Point landmark of the static map -> the last frame it was an inlier of the static
  // registration in (where a detected object still stood: ObjectHistories).
  std::unordered_map<LandmarkId, int> static_inlier_frame;
  // The last frame static landmark `l`, made in `first_frame`, was seen where it was made: the
  // later of that frame and the last frame it was a static inlier in.
  int LastSeenInPlace(LandmarkId l, int first_frame) const {
    const auto it = static_inlier_frame.find(l);
    return it == static_inlier_frame.end() ? first_frame : std::max(first_frame, it->second);
  }
  bool initialised = false;
  // Frame-based registration's descriptor indices, reused while a map's local landmark set is
  // unchanged (most frames: keyframes are added only after enough motion). 4 entries: the static
  // map's local and full sets and two object maps'.
  DescriptorIndexCache index_cache{4};
  // Keypoints the detector found in the last frame with a front end (-1: none yet): a speed
  // hint for the next frame's SIFT (PointOptions::describe_kept_surplus), never a result.
  int last_points_detected = -1;
  // The next frame's loading and front end, running on a worker (overlap_frontend). Declared
  // last: destroyed first, so the worker finishes before the members it reads go away.
  int prefetch_frame = -1;
  std::future<Extracted> prefetch;

  // Reads only the options, the camera and the vocabulary, so it can run on the prefetch worker
  // while the tracking thread works on the maps.
  Extracted Extract(const FrameLoader& load, int expected_detections) const {
    Extracted x;
    x.images = load();
    Timer t;
    x.fr = ExtractFrameFeatures(x.images.bgr, x.images.depth, cam, o.frontend, vocab,
                                expected_detections);
    x.frontend_ms = t.ElapsedMs();
    return x;
  }
  // Waits for a prefetch nobody will take (another frame was asked for, or the run ends). Its
  // error, if any, is dropped with it: that frame's images are loaded again if it is processed.
  void DropPrefetch() {
    if (!prefetch.valid()) return;
    prefetch_frame = -1;
    try {
      prefetch.get();
    } catch (const std::exception&) {
    }
  }
};

const std::vector<std::string>& Pipeline::StageNames() {
  static const std::vector<std::string> names = {"frontend",
                                                 "static_registration",
                                                 "object_registration",
                                                 "classification",
                                                 "detection",
                                                 "map_update",
                                                 "ba"};
  return names;
}

Pipeline::Pipeline(const PipelineOptions& options, const Intrinsics& camera,
                   const Vocabulary* vocab, uint64_t seed, cv::Mat init_object_mask)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  impl_->o = options;
  impl_->cam = camera;
  impl_->vocab = vocab;
  impl_->seed = seed;
  impl_->init_mask = init_object_mask;
  if (vocab) {
    const std::string want = options.frontend.points.DescriptorName();
    JR_CHECK(vocab->descriptor == want, "vocabulary: trained on ", vocab->descriptor,
             " descriptors but frontend.points gives ", want,
             want == "orb" ? " (use vocabulary=scenes/vocab/orb_k64.vocab)"
                           : " (use a vocabulary trained with the same points options)");
  }
  if (!init_object_mask.empty()) {
    JR_CHECK(init_object_mask.cols == camera.width && init_object_mask.rows == camera.height,
             "init.object_mask: the mask is " + std::to_string(init_object_mask.cols) + "x" +
                 std::to_string(init_object_mask.rows) + ", the sequence " +
                 std::to_string(camera.width) + "x" + std::to_string(camera.height));
  }
}

Pipeline::~Pipeline() = default;

FrameOutput Pipeline::SkipFrame(int frame, double timestamp, const std::string& reason) {
  FrameOutput out;
  out.frame = frame;
  out.timestamp = timestamp;
  // The frame could not be processed (unreadable or malformed input): the tracker lost it.
  out.status = "lost";
  out.reason = reason;
  for (const Map& m : maps_) out.stats[m.id()] = Stats(m);
  for (MapTrack& t : impl_->tracks) t.Lost();
  impl_->last_candidate_landmarks.clear();  // not the previous frame's any more
  impl_->last_held_landmarks.clear();       // likewise
  impl_->evidence = 0;                      // nor frames in a row
  for (const std::string& s : StageNames()) out.timings_ms.emplace_back(s, 0.0);
  return out;
}

FrameOutput Pipeline::ProcessFrame(int frame, double timestamp, const cv::Mat& bgr,
                                   const cv::Mat& depth) {
  return ProcessFrame(
      frame, timestamp,
      [&bgr, &depth] {
        return FrameImages{bgr, depth};
      },
      -1, nullptr);
}

FrameOutput Pipeline::ProcessFrame(int frame, double timestamp, const FrameLoader& load,
                                   int next_frame, FrameLoader next) {
  Impl& I = *impl_;
  // The previous frame's detection candidates; this frame's replace them only where detection
  // runs, so any frame that does not reach it (no features, static map lost) breaks the chain.
  const std::unordered_set<LandmarkId> last_candidates =
      std::exchange(I.last_candidate_landmarks, {});
  const std::unordered_map<LandmarkId, int> last_held = std::exchange(I.last_held_landmarks, {});
  const int last_evidence = std::exchange(I.evidence, 0);  // detection.evidence_frames, likewise
  const PipelineOptions& o = I.o;
  FrameOutput out;
  out.frame = frame;
  out.timestamp = timestamp;
  std::map<std::string, double> ms;
  for (const std::string& s : StageNames()) ms[s] = 0.0;

  // Asynchronous bundle adjustment results merge here, under the adjuster's lock, at a frame
  // boundary (so a frame never sees half of a result).
  {
    Timer t;
    for (size_t k = 0; k < maps_.size(); ++k) {
      if (!I.tracks[k].async) continue;
      if (auto done = I.tracks[k].async->TakeResult()) {
        if (done->result.success) {
          MergeAdjustedMap(done->adjusted, done->snapshot_keyframes, &maps_[k]);
          out.events.push_back("ba merged map " + std::to_string(k) + " at frame " +
                               std::to_string(frame) + " (" +
                               std::to_string(done->snapshot_keyframes) + " keyframes, " +
                               std::to_string(done->result.total_ms) + " ms)");
        }
      }
    }
    ms["ba"] += t.ElapsedMs();
  }

  Extracted x;
  if (I.prefetch.valid() && I.prefetch_frame == frame) {
    I.prefetch_frame = -1;
    x = I.prefetch.get();  // rethrows the error of this frame's load or front end
  } else {
    I.DropPrefetch();
    x = I.Extract(load, I.last_points_detected);
  }
  I.last_points_detected = x.fr.points_detected;
  if (next && o.overlap_frontend) {
    I.prefetch_frame = next_frame;
    I.prefetch =
        std::async(std::launch::async, [&I, next = std::move(next), hint = I.last_points_detected] {
          return I.Extract(next, hint);
        });
  }
  const cv::Mat& depth = x.images.depth;
  const FrameFeatures& f = x.fr.features;
  ms["frontend"] = x.frontend_ms;
  // RegistrationConfig::photometric_verification: the frame's smoothed grey image, for the check
  // and for the object maps' new keyframes (UpdateMap copies it and the depth).
  cv::Mat photo_image;
  if (o.registration.photometric_verification && !x.images.bgr.empty() && depth.type() == CV_32F &&
      depth.size() == x.images.bgr.size()) {
    photo_image = PhotometricImage(x.images.bgr, o.registration.photometric);
  }
  auto keep_images = [&](MapUpdateInput* in) {
    if (photo_image.empty()) return;
    in->image = photo_image;
    in->depth = depth;
  };

  auto finish = [&](FrameOutput& res) {
    for (const Map& m : maps_) res.stats[m.id()] = Stats(m);
    double total = 0.0;
    for (const std::string& s : StageNames()) {
      res.timings_ms.emplace_back(s, ms[s]);
      total += ms[s];
    }
    (void)total;
  };

  Classification cls;
  cls.point_map.assign(f.points.size(), -1);
  cls.plane_map.assign(f.planes.size(), -1);
  auto make_labels = [&]() {
    for (size_t i = 0; i < f.points.size(); ++i) {
      const PointMeasurement& p = f.points[i];
      out.labels.push_back({p.has_depth, p.uv.x(), p.uv.y(), p.has_depth ? p.p_in_camera.z() : 0.0,
                            p.segment, cls.point_map[i]});
    }
    // Segment labels: a plane segment takes its plane's map, a depth segment the majority of
    // its points' maps; segments without any assigned measurement stay "none".
    std::vector<uint16_t> seg_label(f.segments.size(), kNoLabel);
    for (size_t s = 0; s < f.segments.size(); ++s) {
      const Segment& seg = f.segments[s];
      if (seg.plane >= 0 && cls.plane_map[static_cast<size_t>(seg.plane)] >= 0) {
        seg_label[s] = static_cast<uint16_t>(cls.plane_map[static_cast<size_t>(seg.plane)]);
        continue;
      }
      std::map<int, int> votes;
      for (int p : seg.points) {
        const int m = cls.point_map[static_cast<size_t>(p)];
        if (m >= 0) ++votes[m];
      }
      int best = -1, best_n = 0;
      for (const auto& [m, n] : votes) {
        if (n > best_n) best = m, best_n = n;
      }
      if (best >= 0) seg_label[s] = static_cast<uint16_t>(best);
    }
    out.label_image = cv::Mat(I.cam.height, I.cam.width, CV_16UC1, cv::Scalar(kNoLabel));
    if (!f.segment_labels.empty()) {
      for (int v = 0; v < f.segment_labels.rows; ++v) {
        const int* src = f.segment_labels.ptr<int>(v);
        uint16_t* dst = out.label_image.ptr<uint16_t>(v);
        for (int u = 0; u < f.segment_labels.cols; ++u) {
          if (src[u] >= 0) dst[u] = seg_label[static_cast<size_t>(src[u])];
        }
      }
    }
  };

  if (f.points.empty() && f.planes.empty()) {
    out.status = "lost";
    out.reason = "no features";
    for (MapTrack& t : I.tracks) t.Lost();
    make_labels();
    finish(out);
    return out;
  }

  // --- First frame: the static map (and, with init.object_mask, object map 1). ---
  if (!I.initialised) {
    Timer t;
    std::vector<bool> seg_is_object(f.segments.size(), false);
    if (!I.init_mask.empty() && !f.segment_labels.empty()) {
      std::vector<int> inside(f.segments.size(), 0), total(f.segments.size(), 0);
      for (int v = 0; v < f.segment_labels.rows; ++v) {
        for (int u = 0; u < f.segment_labels.cols; ++u) {
          const int s = f.segment_labels.at<int>(v, u);
          if (s < 0) continue;
          ++total[static_cast<size_t>(s)];
          const bool m = I.init_mask.depth() == CV_16U ? I.init_mask.at<uint16_t>(v, u) != 0
                                                       : I.init_mask.at<uint8_t>(v, u) != 0;
          inside[static_cast<size_t>(s)] += m;
        }
      }
      for (size_t s = 0; s < f.segments.size(); ++s) {
        seg_is_object[s] =
            total[s] > 0 && inside[s] > o.init.min_overlap * static_cast<double>(total[s]);
      }
    }
    MapUpdateInput st, ob;
    for (MapUpdateInput* in : {&st, &ob}) {
      in->frame = frame;
      in->timestamp = timestamp;
      in->features = &f;
      in->camera = &I.cam;
      in->force_keyframe = true;
    }
    for (size_t i = 0; i < f.points.size(); ++i) {
      const int s = f.points[i].segment;
      const bool obj = s >= 0 && seg_is_object[static_cast<size_t>(s)];
      (obj ? ob : st).points.push_back(static_cast<int>(i));
      cls.point_map[i] = obj ? 1 : 0;
    }
    for (size_t i = 0; i < f.planes.size(); ++i) {
      const int s = f.planes[i].segment;
      const bool obj = s >= 0 && seg_is_object[static_cast<size_t>(s)];
      (obj ? ob : st).planes.push_back(static_cast<int>(i));
      cls.plane_map[i] = obj ? 1 : 0;
    }
    maps_.emplace_back(0);
    maps_[0].created_frame = frame;
    UpdateMap(&maps_[0], st, o.mapping);
    I.tracks.emplace_back();
    I.tracks[0].Localised(Rigid3::Identity(), frame);
    out.world_from_camera = Rigid3::Identity();
    if (!ob.points.empty() || !ob.planes.empty()) {
      maps_.emplace_back(1);
      maps_[1].created_frame = frame;
      keep_images(&ob);
      UpdateMap(&maps_[1], ob, o.mapping);
      I.tracks.emplace_back();
      I.tracks[1].Localised(Rigid3::Identity(), frame);
      I.tracks[1].static_from_map_before_motion = Rigid3::Identity();  // both: camera 0
      out.camera_from_objectmap[1] = Rigid3::Identity();
      out.events.push_back("object map 1 seeded from init.object_mask at frame " +
                           std::to_string(frame));
    }
    for (size_t k = 0; k < maps_.size(); ++k) {
      if (o.ba.async()) I.tracks[k].async = std::make_unique<AsyncBundleAdjuster>(I.cam, o.ba);
    }
    I.initialised = true;
    ms["map_update"] = t.ElapsedMs();
    make_labels();
    finish(out);
    return out;
  }

  // --- Frame-based registration to the static map (last N keyframes; all when lost). ---
  Timer t_static;
  MapTrack& st_track = I.tracks[0];
  // Unguided descriptor matching first: detection needs the matches of moved points to their
  // old landmarks, which matching by projection would not find.
  const std::optional<Rigid3> st_pred = st_track.Predict();
  const uint64_t st_seed = DeriveSeed(I.seed, static_cast<uint64_t>(frame) * 1024);
  FrameRegistrationOptions unguided = o.registration.frame;
  unguided.guided_when_predicted = false;
  MatchedRegistration sreg =
      RegisterToMap(f, I.cam, maps_[0], st_track.tracked_last ? o.mapping.local_keyframes : 0,
                    st_pred, unguided, st_seed, &I.index_cache);
  const MatchedRegistration first_static = sreg;
  if (!sreg.reg.success && st_pred && o.registration.static_guided_fallback) {
    // Views of mostly new surfaces give many chance descriptor matches and a low inlier ratio;
    // matching by projection under the constant-velocity prediction does not.
    FrameRegistrationOptions guided = o.registration.frame;
    guided.guided_when_predicted = true;
    sreg = RegisterToMap(f, I.cam, maps_[0], o.mapping.local_keyframes, st_pred, guided,
                         st_seed + 1, &I.index_cache);
  }
  if (!sreg.reg.success && st_track.tracked_last) {
    // Relocalise over every keyframe before declaring the frame lost.
    sreg =
        RegisterToMap(f, I.cam, maps_[0], 0, std::nullopt, unguided, st_seed + 2, &I.index_cache);
  }
  bool static_ok = sreg.reg.success;
  std::unordered_set<int> static_outlier;
  if (static_ok) {
    for (const DescriptorMatch& m : sreg.matches) static_outlier.insert(m.query);
    for (const auto& m : sreg.reg.point_inliers) static_outlier.erase(m.measurement);
  }
  ms["static_registration"] = t_static.ElapsedMs();

  // --- Frame- and segment-based registration to every object map. ---
  Timer t_obj;
  std::vector<ObjectRegistration> oregs(maps_.size());
  for (size_t k = 1; k < maps_.size(); ++k) {
    MapTrack& tr = I.tracks[k];
    const std::optional<Rigid3> pred = tr.Predict();
    const uint64_t s = DeriveSeed(I.seed, static_cast<uint64_t>(frame) * 1024 + 2 * k + 2);
    MatchedRegistration freg = RegisterToMap(f, I.cam, maps_[k], o.mapping.local_keyframes, pred,
                                             o.registration.object_frame, s, &I.index_cache);
    if (!freg.reg.success && pred && o.registration.object_frame.guided_when_predicted) {
      // The prediction may be off (an abrupt motion): match by descriptors instead.
      freg = RegisterToMap(f, I.cam, maps_[k], o.mapping.local_keyframes, std::nullopt,
                           o.registration.object_frame, s + 7, &I.index_cache);
    }
    const LandmarkSet all = BuildLandmarkSet(maps_[k], 0);
    SegmentRegistrationResult seg;
    seg.registration.reason = "segment-based registration off";
    if (o.registration.segment_based) {
      seg = RegisterSegments(f, I.cam, all, o.registration.segment, s + 1);
    }
    oregs[k] = FuseObjectRegistrations(freg.reg, seg, o.registration, o.min_object_inliers);
    if (!oregs[k].success && o.registration.plane_relocalisation) {
      // The frame planes that are the static map's: its plane inliers, except those whose
      // landmark the static map made while this map was lost (it may have taken the object's
      // faces then; relocalisation reclaims them).
      std::unordered_set<int> static_planes;
      if (static_ok) {
        for (const MeasurementLandmark& m : sreg.reg.plane_inliers) {
          const bool recent = o.registration.plane_hypotheses_on_recent_static &&
                              CreatedAfter(maps_[0].planes(), m.landmark, tr.last_tracked_frame);
          if (!recent) static_planes.insert(m.measurement);
        }
      }
      bool photometric = false;
      const RegistrationResult pl =
          RegisterByPlaneHypotheses(f, I.cam, maps_[k], all, static_planes, o.registration,
                                    o.min_object_inliers, s + 11, photo_image, depth, &photometric);
      if (pl.success) {
        // A photometrically verified pose counts with photometric_min_inliers.
        oregs[k] = FuseObjectRegistrations(
            pl, SegmentRegistrationResult{}, o.registration,
            photometric ? std::min(o.min_object_inliers, pl.num_inliers) : o.min_object_inliers);
        oregs[k].by_planes = oregs[k].success;
        // The frame planes associated with the map's planes under the verified pose are the
        // object's faces: their segments are matched segments (Algorithm 1 gives them to the
        // object whole), so the map grows by the new view instead of by the few point inliers.
        for (const MeasurementLandmark& m : oregs[k].plane_inliers) {
          const int seg_id = f.planes[static_cast<size_t>(m.measurement)].segment;
          if (seg_id >= 0 &&
              std::find(oregs[k].matched_segments.begin(), oregs[k].matched_segments.end(),
                        seg_id) == oregs[k].matched_segments.end()) {
            oregs[k].matched_segments.push_back(seg_id);
          }
        }
      }
    }
    std::string rescue_log;
    if (!oregs[k].success && o.registration.photometric_frame_poses && !photo_image.empty() &&
        freg.reg.success && freg.reg.num_inliers >= o.registration.photometric_min_inliers) {
      // A frame-based pose just below min_object_inliers (below it, as the fusion above failed:
      // a curved object turning shows few SIFT points it knows; a cylinder gives no plane
      // hypotheses) counts when the photometric check agrees on its inliers' segments.
      std::vector<int> segments;
      auto add = [&](int sg) {
        if (sg >= 0 && std::find(segments.begin(), segments.end(), sg) == segments.end()) {
          segments.push_back(sg);
        }
      };
      for (const MeasurementLandmark& m : freg.reg.point_inliers) {
        add(f.points[static_cast<size_t>(m.measurement)].segment);
      }
      for (const MeasurementLandmark& m : freg.reg.plane_inliers) {
        add(f.planes[static_cast<size_t>(m.measurement)].segment);
      }
      const PhotometricScore ps =
          ScorePhotometric(photo_image, depth, f.segment_labels, segments, I.cam,
                           freg.reg.map_from_camera, maps_[k], o.registration.photometric);
      const bool agrees = ps.Agrees(o.registration.photometric_min_ncc);
      if (agrees) {
        oregs[k] = FuseObjectRegistrations(freg.reg, SegmentRegistrationResult{}, o.registration,
                                           freg.reg.num_inliers);
        oregs[k].by_photometric = oregs[k].success;
      }
      rescue_log = ", photometric check of the frame-based pose " + DescribePhotometric(ps) +
                   (agrees ? ": counts" : "");
    }
    LogDebug("frame ", frame, " object map ", k, ": frame-based ",
             freg.reg.success ? "ok" : freg.reg.reason, " (", freg.reg.num_matched, " matched, ",
             freg.reg.num_inliers, " inliers), segment-based ",
             seg.registration.success ? "ok" : seg.registration.reason, " (",
             seg.registration.num_matched, " matched, ", seg.registration.num_inliers, " inliers, ",
             seg.attempts.size(), " attempts, ", seg.matched_segments.size(),
             " matched segments), landmarks ", all.points.size(), rescue_log);
    if (oregs[k].success && (!tr.tracked_last || oregs[k].by_planes)) {
      out.events.push_back("object map " + std::to_string(k) + " relocalised at frame " +
                           std::to_string(frame) +
                           (oregs[k].by_planes        ? " (plane hypotheses)"
                            : oregs[k].by_segments    ? " (segment-based)"
                            : oregs[k].by_photometric ? " (frame-based, photometric)"
                                                      : " (frame-based)"));
    }
  }
  ms["object_registration"] = t_obj.ElapsedMs();

  // --- Classification (Algorithm 1, several object maps). ---
  Timer t_cls;
  std::vector<ObjectClaims> claims;
  for (size_t k = 1; k < maps_.size(); ++k) {
    ObjectClaims c;
    c.map = static_cast<MapId>(k);
    c.success = oregs[k].success;
    c.num_inliers = oregs[k].num_inliers;
    c.matched_segments = oregs[k].matched_segments;
    for (const auto& m : oregs[k].point_inliers) c.point_inliers.push_back(m.measurement);
    for (const auto& m : oregs[k].plane_inliers) c.plane_inliers.push_back(m.measurement);
    claims.push_back(std::move(c));
  }
  cls = ClassifyMeasurements(f, static_ok, claims);
  if (!static_ok && !first_static.matches.empty()) {
    // Multi-group registration: when an object dominates the view its points match static
    // landmarks by chance and sink the static inlier ratio; register the static map again with
    // only the measurements no object map claimed.
    std::vector<DescriptorMatch> rest;
    for (const DescriptorMatch& m : first_static.matches) {
      if (cls.point_map[static_cast<size_t>(m.query)] <= 0) rest.push_back(m);
    }
    if (rest.size() < first_static.matches.size()) {
      const std::vector<IndexPair> plane_pairs =
          st_pred
              ? MatchPlanes(f.planes, first_static.set.planes, *st_pred,
                            o.registration.frame.predicted_planes)
              : AllPlanePairs(f, first_static.set, o.registration.frame.max_unguided_plane_pairs);
      std::vector<IndexPair> free_planes;
      for (const IndexPair& pp : plane_pairs) {
        if (cls.plane_map[static_cast<size_t>(pp.measurement)] <= 0) free_planes.push_back(pp);
      }
      MatchedRegistration again;
      again.set = first_static.set;
      again.matches = rest;
      again.reg = RegisterMatches(f, I.cam, again.set, rest, free_planes,
                                  o.registration.frame.ransac, st_seed + 3);
      if (again.reg.success) {
        sreg = std::move(again);
        static_ok = true;
        static_outlier.clear();
        for (const DescriptorMatch& m : sreg.matches) static_outlier.insert(m.query);
        for (const auto& m : sreg.reg.point_inliers) static_outlier.erase(m.measurement);
        cls = ClassifyMeasurements(f, static_ok, claims);
        out.events.push_back(
            "static map registered without the object maps' measurements at frame " +
            std::to_string(frame));
      }
    }
  }
  // The static registration's point inliers, and their count per segment (the claim extension
  // and the detection both use them).
  std::unordered_set<int> static_inlier;
  for (const auto& m : sreg.reg.point_inliers) {
    static_inlier.insert(m.measurement);
    if (static_ok) I.static_inlier_frame[m.landmark] = frame;
  }
  std::vector<int> static_inliers_of_segment(f.segments.size(), 0);
  for (const int i : static_inlier) {
    const int sg = f.points[static_cast<size_t>(i)].segment;
    if (sg >= 0) ++static_inliers_of_segment[static_cast<size_t>(sg)];
  }
  std::optional<std::map<std::pair<int, int>, int>> adjacency;  // computed when first needed
  if (static_ok && o.detection.grow_to_adjacent && !f.segment_labels.empty()) {
    std::unordered_set<int> static_plane_inlier;
    for (const auto& m : sreg.reg.plane_inliers) static_plane_inlier.insert(m.measurement);
    ExtendObjectClaims(f, depth, static_inlier, static_plane_inlier, static_inliers_of_segment,
                       oregs, maps_, o.detection, &adjacency, &cls);
  }
  // Beyond the paper: while an object map is lost its measurements fall to the static map, and
  // the static keyframes of that time make static landmarks of them; such a landmark stays a
  // static inlier while the object stands still (the plane hypotheses still try its planes:
  // RegistrationConfig::plane_hypotheses_on_recent_static), and it grows the static map on the
  // object and keeps the object's segments static. An object map that
  // relocalises in this frame takes them back: the static landmarks created since its last
  // tracked frame that are static inliers of its own registration inliers of this frame leave
  // the static map, with the static keyframe segments mostly made of them (as (a) does at
  // detection). Only its inliers: a wrong relocalisation removes little.
  if (static_ok && o.detection.reclaim_on_relocalisation) {
    std::vector<LandmarkId> points, planes;
    for (size_t k = 1; k < oregs.size(); ++k) {
      const MapTrack& tr = I.tracks[k];
      if (!oregs[k].success || tr.tracked_last) continue;
      std::unordered_set<int> point_in, plane_in;
      for (const auto& m : oregs[k].point_inliers) point_in.insert(m.measurement);
      for (const auto& m : oregs[k].plane_inliers) plane_in.insert(m.measurement);
      for (const MeasurementLandmark& m : sreg.reg.point_inliers) {
        if (point_in.count(m.measurement) &&
            CreatedAfter(maps_[0].points(), m.landmark, tr.last_tracked_frame)) {
          points.push_back(m.landmark);
        }
      }
      for (const MeasurementLandmark& m : sreg.reg.plane_inliers) {
        if (plane_in.count(m.measurement) &&
            CreatedAfter(maps_[0].planes(), m.landmark, tr.last_tracked_frame)) {
          planes.push_back(m.landmark);
        }
      }
    }
    const auto [np, nl] =
        RemoveWithSegments(&maps_[0], points, planes, o.detection.segment_removal_fraction);
    if (np + nl > 0) {
      out.events.push_back("reclaimed " + std::to_string(np) + " point and " + std::to_string(nl) +
                           " plane landmarks from the static map at frame " +
                           std::to_string(frame));
    }
  }
  ms["classification"] = t_cls.ElapsedMs();

  // --- Moving-object detection on the measurements no object map claimed. ---
  Timer t_det;
  const DetectionOptions& d = o.detection;
  bool detected = false;
  // Segments that look moving but started no map in this frame (held back from the static map),
  // for at most detection.hold_back_frames frames in a row, counted by their matched landmarks.
  std::unordered_set<int> suspect_segments;
  std::unordered_map<LandmarkId, int> held_landmarks;
  auto hold_back = [&](const std::vector<int>& segments, const std::vector<LandmarkId>& matched) {
    if (d.hold_back_frames <= 0) return;
    int streak = 0;  // frames in a row held back so far
    for (LandmarkId id : matched) {
      const auto it = last_held.find(id);
      if (it != last_held.end()) streak = std::max(streak, it->second);
    }
    if (streak >= d.hold_back_frames) return;
    suspect_segments.insert(segments.begin(), segments.end());
    for (LandmarkId id : matched) held_landmarks[id] = std::max(held_landmarks[id], streak + 1);
  };
  if (static_ok && d.enabled && static_cast<int>(maps_.size()) - 1 < d.max_object_maps) {
    std::unordered_map<int, const DescriptorMatch*> static_match;  // frame point -> its match
    for (const DescriptorMatch& m : sreg.matches) static_match[m.query] = &m;
    std::unordered_map<LandmarkId, Eigen::Vector3d> lm_pos;
    for (const PointLandmark& p : sreg.set.points) lm_pos[p.id] = p.p_in_map;

    struct Candidate {
      int segment;
      std::vector<Eigen::Vector3d> p_cam, p_map;  // outlier matches
      std::vector<LandmarkId> outlier_landmarks;  // their static landmarks
      std::vector<const DescriptorMatch*> outlier_matches;
      std::vector<LandmarkId> matched_landmarks;
      Alignment motion;  // map_from_camera of the segment's own motion
      // detection.weak_candidate_outliers: outliers sharing the motion, whether the old places
      // show they were left, whether one of those landmarks moved in the previous frame too.
      int agree = 0;
      bool vacated = false, seen_before = false;
    };
    std::vector<Candidate> cands;
    std::unordered_set<LandmarkId> candidate_landmarks;  // this frame's, for the next frame
    for (size_t s = 0; s < f.segments.size(); ++s) {
      const Segment& seg = f.segments[s];
      bool claimed = false;
      for (int p : seg.points) claimed |= cls.point_map[static_cast<size_t>(p)] > 0;
      if (seg.plane >= 0) claimed |= cls.plane_map[static_cast<size_t>(seg.plane)] > 0;
      if (claimed) continue;
      Candidate c;
      c.segment = static_cast<int>(s);
      int matched = 0, outliers = 0;
      for (int p : seg.points) {
        const PointMeasurement& pm = f.points[static_cast<size_t>(p)];
        auto it = static_match.find(p);
        if (!pm.has_depth || it == static_match.end()) continue;
        const LandmarkId landmark = sreg.set.points[static_cast<size_t>(it->second->train)].id;
        ++matched;
        c.matched_landmarks.push_back(landmark);
        if (static_inlier.count(p)) continue;
        ++outliers;
        c.p_cam.push_back(pm.p_in_camera);
        c.p_map.push_back(lm_pos[landmark]);
        c.outlier_landmarks.push_back(landmark);
        c.outlier_matches.push_back(it->second);
      }
      if (matched >= 3) {
        LogDebug("frame ", frame, " segment ", s, ": ", seg.points.size(), " points, ", matched,
                 " static-matched, ", outliers, " outliers");
      }
      const double ratio =
          matched >= d.large_segment_matched ? d.min_outlier_ratio_large : d.min_outlier_ratio;
      if (matched < d.min_matched || outliers < d.min_outliers || outliers < ratio * matched) {
        continue;
      }
      // The outlier matches of a moving segment share one rigid motion; wrong descriptor
      // matches (repeated texture) do not. Fit, drop far pairs, refit, count agreeing pairs.
      c.motion = RobustMotion(c.p_cam, c.p_map, d.motion_consistency_m);
      int agree = 0;
      std::vector<LandmarkId> agreeing;
      if (c.motion.success) {
        for (size_t i = 0; i < c.p_cam.size(); ++i) {
          if ((c.motion.b_from_a * c.p_cam[i] - c.p_map[i]).norm() < d.motion_consistency_m) {
            ++agree;
            agreeing.push_back(c.outlier_landmarks[i]);
          }
        }
      }
      LogDebug("frame ", frame, " segment ", s, ": candidate, ", agree, " of ", c.p_cam.size(),
               " outliers share one motion");
      if (agree < d.min_outliers || agree < 0.5 * static_cast<double>(c.p_cam.size())) {
        hold_back({c.segment}, c.matched_landmarks);
        continue;
      }
      // Repeated texture gives consistent wrong matches too, shifted by the texture's period.
      // A real mover vacated its old place: there the camera now sees another depth. When the
      // apparent motion is large and most old places still hold their surface, reject, unless
      // (detection.texture_twins) most of those places show no twin of their landmark: a frame
      // keypoint within texture_twin_radius_px whose descriptor is about as close to the landmark's
      // as the outlier's own match, as a repeated texture shows; an object that slid along its own
      // face covers its old places with other parts of its texture.
      {
        const Rigid3 camera_from_map = sreg.reg.map_from_camera.Inverse();
        std::vector<double> shift;
        int still_there = 0, checked = 0, twins = 0;
        for (size_t i = 0; i < c.p_cam.size(); ++i) {
          shift.push_back(
              (c.motion.b_from_a * c.p_cam[i] - sreg.reg.map_from_camera * c.p_cam[i]).norm());
          const Eigen::Vector3d q = camera_from_map * c.p_map[i];
          if (q.z() < 0.1) continue;
          const Eigen::Vector2d uv = I.cam.Project(q);
          if (!I.cam.InImage(uv.x(), uv.y()) || depth.empty()) continue;
          const float z = depth.at<float>(static_cast<int>(std::lround(uv.y())),
                                          static_cast<int>(std::lround(uv.x())));
          if (!(z > 0)) continue;
          ++checked;
          if (std::abs(z - q.z()) >= std::max(0.01, 3.0 * DepthSigma(q.z()))) continue;
          ++still_there;
          if (d.texture_twins)
            twins += HasTextureTwin(f, uv, sreg.set.descriptors, *c.outlier_matches[i], d);
        }
        const double median_shift = shift.empty() ? 0.0 : Median(std::move(shift));
        LogDebug("frame ", frame, " segment ", s, ": shift ", median_shift, " m, ", still_there,
                 " of ", checked, " old places still occupied",
                 d.texture_twins ? ", " + std::to_string(twins) + " with a texture twin" : "");
        if (median_shift > d.vacated_check_min_shift_m && checked >= 3 &&
            still_there > d.max_still_occupied * checked &&
            (!d.texture_twins || 2 * twins >= still_there)) {
          continue;
        }
        c.agree = agree;
        c.vacated = checked >= 3 && still_there <= d.max_still_occupied * checked &&
                    median_shift > d.vacated_check_min_shift_m;
        for (LandmarkId id : agreeing) c.seen_before |= last_candidates.count(id) > 0;
        candidate_landmarks.insert(agreeing.begin(), agreeing.end());
      }
      cands.push_back(std::move(c));
    }
    I.last_candidate_landmarks = std::move(candidate_landmarks);
    I.evidence = cands.empty() ? 0 : last_evidence + 1;
    if (!cands.empty() && I.evidence < d.evidence_frames) {
      for (const Candidate& c : cands) hold_back({c.segment}, c.matched_landmarks);  // pending
    }
    if (!cands.empty() && I.evidence >= d.evidence_frames) {
      // Groups of consistent motion (beyond the paper (b)); without splitting one group.
      std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
        return a.p_cam.size() != b.p_cam.size() ? a.p_cam.size() > b.p_cam.size()
                                                : a.segment < b.segment;
      });
      auto median_residual = [](const Rigid3& T, const Candidate& c) {
        std::vector<double> r;
        for (size_t i = 0; i < c.p_cam.size(); ++i)
          r.push_back((T * c.p_cam[i] - c.p_map[i]).norm());
        return Median(std::move(r));
      };
      struct Group {
        std::vector<int> members;  // indices into cands
        Rigid3 motion;
        bool has_motion = false;
      };
      std::vector<Group> groups;
      // The matched points of a group's members: in the camera, and their static landmarks.
      auto group_pairs = [&](const Group& g) {
        std::pair<std::vector<Eigen::Vector3d>, std::vector<Eigen::Vector3d>> ab;
        for (int m : g.members) {
          const Candidate& c = cands[static_cast<size_t>(m)];
          ab.first.insert(ab.first.end(), c.p_cam.begin(), c.p_cam.end());
          ab.second.insert(ab.second.end(), c.p_map.begin(), c.p_map.end());
        }
        return ab;
      };
      // The static landmarks the group's members matched (inliers or not).
      auto group_landmarks = [&](const Group& g) {
        std::vector<LandmarkId> l;
        for (int m : g.members) {
          const auto& c = cands[static_cast<size_t>(m)].matched_landmarks;
          l.insert(l.end(), c.begin(), c.end());
        }
        return l;
      };
      for (size_t i = 0; i < cands.size(); ++i) {
        int joined = -1;
        for (size_t g = 0; g < groups.size() && joined < 0; ++g) {
          if (!d.split_by_motion) {
            joined = static_cast<int>(g);
          } else if (groups[g].has_motion &&
                     median_residual(groups[g].motion, cands[i]) < d.motion_consistency_m) {
            joined = static_cast<int>(g);
          } else if (cands[i].motion.success &&
                     median_residual(cands[i].motion.b_from_a, cands[groups[g].members[0]]) <
                         d.motion_consistency_m) {
            joined = static_cast<int>(g);
          }
        }
        if (joined < 0) {
          if (d.split_by_motion && !cands[i].motion.success && !groups.empty()) continue;
          groups.push_back(
              {{static_cast<int>(i)}, cands[i].motion.b_from_a, cands[i].motion.success});
          continue;
        }
        Group& g = groups[static_cast<size_t>(joined)];
        g.members.push_back(static_cast<int>(i));
        const auto [a, b] = group_pairs(g);
        const Alignment al = AlignUmeyama(a, b, false);
        if (al.success) g.motion = al.b_from_a, g.has_motion = true;
      }
      // A moving segment's neighbours in 3D (touching in the image without a depth jump) that
      // no static landmark explains (no static inliers) join its group: faces of a box seen for
      // the first time have no matches but move with the face that has.
      std::vector<int> group_of_segment(f.segments.size(), -1);
      for (size_t g = 0; g < groups.size(); ++g) {
        for (int m : groups[g].members) {
          group_of_segment[static_cast<size_t>(cands[static_cast<size_t>(m)].segment)] =
              static_cast<int>(g);
        }
      }
      std::map<int, double> group_pixels;
      for (size_t sg = 0; sg < f.segments.size(); ++sg) {
        if (group_of_segment[sg] >= 0)
          group_pixels[group_of_segment[sg]] += f.segments[sg].pixel_count;
      }
      if (d.grow_to_adjacent && !f.segment_labels.empty()) {
        std::vector<bool> claimed_segment(f.segments.size(), false);
        for (size_t i = 0; i < f.points.size(); ++i) {
          if (cls.point_map[i] > 0 && f.points[i].segment >= 0) {
            claimed_segment[static_cast<size_t>(f.points[i].segment)] = true;
          }
        }
        if (!adjacency) adjacency = SegmentAdjacency(f.segment_labels, depth);
        GrowOverAdjacency(
            *adjacency, f.segments, static_inliers_of_segment, d, &group_of_segment, &group_pixels,
            [&](int sg, int) { return !claimed_segment[static_cast<size_t>(sg)]; },
            [](int, int) {});
      }
      std::vector<LandmarkId> moved_out, moved_out_planes;
      // The static plane landmarks of a moving group's planes (ObjectPlaneLandmarks).
      auto static_planes_of = [&](const Group& g, const std::vector<int>& group_planes,
                                  const Rigid3* before, std::vector<LandmarkId>* dst) {
        ObjectPlaneEvidence e;
        for (int m : g.members) {
          const Candidate& c = cands[static_cast<size_t>(m)];
          const int p = f.segments[static_cast<size_t>(c.segment)].plane;
          if (p >= 0) e.member_planes.push_back(p);
          e.matched_points.insert(c.matched_landmarks.begin(), c.matched_landmarks.end());
        }
        e.group_planes = group_planes;
        e.static_from_camera_before = before;
        const PlaneMatchOptions inlier{o.registration.frame.ransac.plane_max_angle_deg,
                                       o.registration.frame.ransac.plane_max_offset_m};
        const std::vector<LandmarkId> l = ObjectPlaneLandmarks(
            f, maps_[0], sreg.set.planes, sreg.reg.plane_inliers, cls.plane_map, e, inlier, d);
        dst->insert(dst->end(), l.begin(), l.end());
      };
      bool joined_any = false;
      for (const Group& g : groups) {
        MapUpdateInput in;
        in.frame = frame;
        in.timestamp = timestamp;
        in.features = &f;
        in.camera = &I.cam;
        in.force_keyframe = true;
        std::set<int> segs;
        const int gi = static_cast<int>(&g - groups.data());
        for (size_t sg = 0; sg < f.segments.size(); ++sg) {
          if (group_of_segment[sg] == gi) segs.insert(static_cast<int>(sg));
        }
        int n3d = 0;
        for (size_t i = 0; i < f.points.size(); ++i) {
          if (f.points[i].segment >= 0 && segs.count(f.points[i].segment)) {
            in.points.push_back(static_cast<int>(i));
            n3d += f.points[i].has_depth;
          }
        }
        if (n3d < d.min_group_points) continue;
        for (size_t i = 0; i < f.planes.size(); ++i) {
          if (f.planes[i].segment >= 0 && segs.count(f.planes[i].segment)) {
            in.planes.push_back(static_cast<int>(i));
          }
        }
        // Parts of a tracked object that its registration missed move like it: since the place
        // the object stood in before it moved, static_from_camera = static_from_map_before *
        // map_from_camera (this frame). Join the best such map.
        if (d.join_tracked_by_motion) {
          const auto [a, b] = group_pairs(g);
          MapId join = -1;
          double best = d.motion_consistency_m;
          for (size_t k = 1; k < oregs.size(); ++k) {
            const auto& before = I.tracks[k].static_from_map_before_motion;
            if (!oregs[k].success || !before || a.empty()) continue;
            const Rigid3 T = *before * oregs[k].map_from_camera;
            std::vector<double> r;
            for (size_t i = 0; i < a.size(); ++i) r.push_back((T * a[i] - b[i]).norm());
            const double residual = Median(std::move(r));
            if (residual < best) best = residual, join = static_cast<MapId>(k);
          }
          if (join > 0) {
            for (int i : in.points) cls.point_map[static_cast<size_t>(i)] = join;
            for (int i : in.planes) cls.plane_map[static_cast<size_t>(i)] = join;
            const Rigid3 before =
                *I.tracks[static_cast<size_t>(join)].static_from_map_before_motion *
                oregs[static_cast<size_t>(join)].map_from_camera;
            static_planes_of(g, in.planes, &before, &moved_out_planes);
            // Its pairs that fit the map's motion are evidence of it too.
            MapTrack& jt = I.tracks[static_cast<size_t>(join)];
            const Rigid3& map_from_camera = oregs[static_cast<size_t>(join)].map_from_camera;
            for (size_t i = 0; i < a.size(); ++i) {
              if ((before * a[i] - b[i]).norm() >= d.motion_consistency_m) continue;
              jt.detection_evidence.in_objectmap.push_back(map_from_camera * a[i]);
              jt.detection_evidence.in_static.push_back(b[i]);
            }
            const std::vector<LandmarkId> matched = group_landmarks(g);
            CopyHistoryPoints(maps_[0],
                              WithSegments(maps_[0], matched, {}, d.segment_removal_fraction).first,
                              &I.tracks[static_cast<size_t>(join)].history_points);
            moved_out.insert(moved_out.end(), matched.begin(), matched.end());
            out.events.push_back(std::to_string(segs.size()) + " moving segment(s), " +
                                 std::to_string(n3d) + " 3D points joined object map " +
                                 std::to_string(join) + " by its motion at frame " +
                                 std::to_string(frame));
            joined_any = true;
            continue;
          }
        }
        // A weak group (fewer than weak_candidate_outliers outliers share its motion, and no
        // old place shows it was left) has nothing but those few matches for it, and noise can
        // give that in one frame (static_only): it starts a map only when one of its landmarks
        // moved in the previous frame too.
        int agree = 0;
        bool vacated = false, seen_before = false;
        for (int m : g.members) {
          const Candidate& c = cands[static_cast<size_t>(m)];
          agree += c.agree;
          vacated |= c.vacated;
          seen_before |= c.seen_before;
        }
        if (agree < d.weak_candidate_outliers && !vacated && !seen_before) {
          LogDebug("frame ", frame, ": a weak group (", agree, " moving outliers in ",
                   g.members.size(), " segment(s), no old place vacated) waits for a second frame");
          hold_back({segs.begin(), segs.end()}, group_landmarks(g));
          continue;
        }
        if (static_cast<int>(maps_.size()) - 1 >= d.max_object_maps) continue;
        const MapId id = static_cast<MapId>(maps_.size());
        maps_.emplace_back(id);
        maps_.back().created_frame = frame;
        keep_images(&in);
        UpdateMap(&maps_.back(), in, o.mapping);
        I.tracks.emplace_back();
        MapTrack& tr = I.tracks.back();
        tr.Localised(Rigid3::Identity(), frame);
        if (g.has_motion) {
          tr.static_from_map_before_motion = g.motion;
          int first = frame;
          for (int m : g.members) {
            for (LandmarkId l : cands[static_cast<size_t>(m)].matched_landmarks) {
              auto it = maps_[0].points().find(l);
              if (it != maps_[0].points().end()) first = std::min(first, it->second.first_frame);
            }
          }
          tr.history_first_frame = first;
          // The last frame the object was seen at its old place: the latest frame in which one
          // of the outliers that share its motion (landmarks made at its old place) was made or
          // was a static inlier.
          // These outliers are also the evidence a refit of the motion must agree with.
          int still = -1;
          for (int m : g.members) {
            const Candidate& c = cands[static_cast<size_t>(m)];
            for (size_t q = 0; q < c.p_cam.size(); ++q) {
              if ((g.motion * c.p_cam[q] - c.p_map[q]).norm() >= d.motion_consistency_m) continue;
              tr.detection_evidence.in_objectmap.push_back(c.p_cam[q]);
              tr.detection_evidence.in_static.push_back(c.p_map[q]);
              const LandmarkId l = c.outlier_landmarks[q];
              const auto p = maps_[0].points().find(l);
              still = std::max(
                  still,
                  I.LastSeenInPlace(l, p == maps_[0].points().end() ? -1 : p->second.first_frame));
            }
          }
          tr.history_last_frame = still < 0 ? frame - 1 : std::min(still, frame - 1);
        }
        if (o.ba.async()) tr.async = std::make_unique<AsyncBundleAdjuster>(I.cam, o.ba);
        for (int i : in.points) cls.point_map[static_cast<size_t>(i)] = id;
        for (int i : in.planes) cls.plane_map[static_cast<size_t>(i)] = id;
        static_planes_of(g, in.planes, g.has_motion ? &g.motion : nullptr, &moved_out_planes);
        out.camera_from_objectmap[id] = Rigid3::Identity();
        const std::vector<LandmarkId> matched = group_landmarks(g);
        if (g.has_motion) {
          CopyHistoryPoints(maps_[0],
                            WithSegments(maps_[0], matched, {}, d.segment_removal_fraction).first,
                            &tr.history_points);
        }
        moved_out.insert(moved_out.end(), matched.begin(), matched.end());
        out.events.push_back("object map " + std::to_string(id) + " created at frame " +
                             std::to_string(frame) + " from " + std::to_string(segs.size()) +
                             " segment(s), " + std::to_string(n3d) + " 3D points");
        detected = true;
      }
      if (detected || joined_any) I.evidence = 0;
      // Beyond the paper (a): the new objects' landmarks leave the static map, with the static
      // keyframe segments mostly made of them.
      if ((detected || joined_any) && d.move_static_landmarks &&
          (!moved_out.empty() || !moved_out_planes.empty())) {
        const auto [points, planes] =
            RemoveWithSegments(&maps_[0], moved_out, moved_out_planes, d.segment_removal_fraction);
        if (points + planes > 0) {
          out.events.push_back("moved " + std::to_string(points) + " point and " +
                               std::to_string(planes) + " plane landmarks out of the static map");
        }
      }
    }
  }
  I.last_held_landmarks = std::move(held_landmarks);
  ms["detection"] = t_det.ElapsedMs();

  // --- Map update: only maps whose registration succeeded. ---
  Timer t_upd;
  std::vector<MapId> new_keyframes;
  auto update = [&](MapId k, const Rigid3& pose, const std::vector<MeasurementLandmark>& pin,
                    const std::vector<MeasurementLandmark>& plin) {
    MapUpdateInput in;
    in.frame = frame;
    in.timestamp = timestamp;
    in.map_from_camera = pose;
    in.features = &f;
    in.camera = &I.cam;
    for (size_t i = 0; i < f.points.size(); ++i) {
      // A static-map measurement that matched a landmark but is no inlier of the pose is
      // suspect (a mover not yet detected, a wrong match): it neither observes nor creates.
      if (k == 0 && static_outlier.count(static_cast<int>(i))) continue;
      if (k == 0 && suspect_segments.count(f.points[i].segment)) continue;
      if (cls.point_map[i] == k) in.points.push_back(static_cast<int>(i));
    }
    for (size_t i = 0; i < f.planes.size(); ++i) {
      if (k == 0 && suspect_segments.count(f.planes[i].segment)) continue;
      if (cls.plane_map[i] == k) in.planes.push_back(static_cast<int>(i));
    }
    in.point_matches = pin;
    in.plane_matches = plin;
    if (k > 0) keep_images(&in);
    if (UpdateMap(&maps_[static_cast<size_t>(k)], in, o.mapping).keyframe_added) {
      new_keyframes.push_back(k);
    }
  };
  if (static_ok) {
    update(0, sreg.reg.map_from_camera, sreg.reg.point_inliers, sreg.reg.plane_inliers);
    out.world_from_camera = sreg.reg.map_from_camera;
    // (Not st_track: I.tracks may have grown.)
    I.tracks[0].Localised(sreg.reg.map_from_camera, frame);
  } else {
    I.tracks[0].Lost();
    out.status = "lost";
    out.reason = "static registration failed: " + sreg.reg.reason;
  }
  for (size_t k = 1; k < oregs.size(); ++k) {
    MapTrack& tr = I.tracks[k];
    if (oregs[k].success) {
      update(static_cast<MapId>(k), oregs[k].map_from_camera, oregs[k].point_inliers,
             oregs[k].plane_inliers);
      out.camera_from_objectmap[static_cast<MapId>(k)] = oregs[k].map_from_camera.Inverse();
      tr.Localised(oregs[k].map_from_camera, frame);
    } else {
      tr.Lost();
    }
  }
  ms["map_update"] = t_upd.ElapsedMs();

  // --- Bundle adjustment of the maps that got a keyframe. ---
  Timer t_ba;
  if (!o.ba.off()) {
    for (MapId k : new_keyframes) {
      MapTrack& tr = I.tracks[static_cast<size_t>(k)];
      if (++tr.keyframes_since_ba < o.ba.every_keyframes) continue;
      if (o.ba.async()) {
        if (tr.async && tr.async->Submit(maps_[static_cast<size_t>(k)])) tr.keyframes_since_ba = 0;
      } else {
        BundleAdjust(&maps_[static_cast<size_t>(k)], I.cam, o.ba);
        tr.keyframes_since_ba = 0;
      }
    }
  }
  ms["ba"] += t_ba.ElapsedMs();

  make_labels();
  finish(out);
  return out;
}

std::vector<ObjectHistory> Pipeline::ObjectHistories() const {
  std::vector<ObjectHistory> out;
  for (size_t k = 1; k < maps_.size() && k < impl_->tracks.size(); ++k) {
    const MapTrack& tr = impl_->tracks[k];
    if (!tr.static_from_map_before_motion || tr.history_first_frame < 0) continue;
    if (tr.history_first_frame >= maps_[k].created_frame) continue;
    ObjectHistory h{static_cast<MapId>(k), tr.history_first_frame, maps_[k].created_frame,
                    *tr.static_from_map_before_motion};
    h.last_still_frame = std::min(tr.history_last_frame, maps_[k].created_frame - 1);
    const DetectionOptions& d = impl_->o.detection;
    if (d.refit_history) {
      // With the static landmarks it took over, those still in the static map at its old place
      // (made before its map, within history_radius_m of one of its landmarks placed there by
      // the detection's motion): a detection takes over only the landmarks its frame matched.
      std::vector<HistoryPoint> hp = tr.history_points;
      std::set<LandmarkId> taken;  // still in the static map without move_static_landmarks
      for (const HistoryPoint& x : hp) taken.insert(x.id);
      std::vector<Eigen::Vector3d> placed;
      for (const auto& [id, p] : maps_[k].points()) {
        placed.push_back(h.static_from_objectmap * p.p_in_map);
      }
      for (const auto& [id, p] : maps_[0].points()) {
        if (p.first_frame >= maps_[k].created_frame || p.descriptor.empty() || taken.count(id)) {
          continue;
        }
        for (const Eigen::Vector3d& x : placed) {
          if ((x - p.p_in_map).squaredNorm() < d.history_radius_m * d.history_radius_m) {
            hp.push_back({p.p_in_map, p.descriptor, id, p.first_frame});
            break;
          }
        }
      }
      HistoryRefitOptions ro;
      ro.tol = d.motion_consistency_m;
      ro.min_inliers = d.refit_history_min_inliers;
      ro.seed = DeriveSeed(impl_->seed, 7919 + k);
      const HistoryRefit refit =
          RefitBeforeMotion(hp, maps_[k], tr.detection_evidence, h.static_from_objectmap, ro);
      h.refit_inliers = static_cast<int>(refit.inliers.size());
      h.history_points = static_cast<int>(hp.size());
      h.evidence = refit.evidence;
      h.evidence_fitting = refit.evidence_fitting;
      h.refit_rejected = refit.rejected;
      if (refit.static_from_objectmap) {
        h.static_from_objectmap = *refit.static_from_objectmap;
        h.refitted = true;
        // The refit's pairs are landmarks at the old place too: the object stood there until
        // the last frame in which one was made or was a static inlier (the second latest of
        // them, so that no single landmark decides).
        std::vector<int> seen;
        for (int i : refit.inliers) {
          const HistoryPoint& x = hp[static_cast<size_t>(i)];
          seen.push_back(impl_->LastSeenInPlace(x.id, x.first_frame));
        }
        std::sort(seen.begin(), seen.end(), std::greater<int>());
        if (seen.size() >= 2) {
          h.last_still_frame =
              std::max(h.last_still_frame, std::min(seen[1], maps_[k].created_frame - 1));
        }
      }
    }
    out.push_back(h);
  }
  return out;
}

std::vector<std::string> Pipeline::Finish() {
  std::vector<std::string> log;
  Impl& I = *impl_;
  I.DropPrefetch();  // a next frame the driver announced but did not process
  if (I.o.ba.off()) return log;
  for (size_t k = 0; k < maps_.size(); ++k) {
    MapTrack& tr = I.tracks[k];
    if (tr.async) {
      tr.async->Wait();
      if (auto done = tr.async->TakeResult(); done && done->result.success) {
        MergeAdjustedMap(done->adjusted, done->snapshot_keyframes, &maps_[k]);
        log.push_back("ba merged map " + std::to_string(k) + " at the end");
      }
    }
    const BundleAdjustmentResult r = BundleAdjust(&maps_[k], I.cam, I.o.ba);
    log.push_back("final ba map " + std::to_string(k) + ": " +
                  (r.success ? "ok" : "skipped (" + r.reason + ")") + ", " +
                  std::to_string(r.residuals) + " residuals, cost " +
                  std::to_string(r.initial_cost) + " -> " + std::to_string(r.final_cost));
  }
  return log;
}

}  // namespace jr
