#include "mapping/map.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "core/error.h"

namespace jr {

void KeyframePolicyOptions::Check() const {
  JR_CHECK(min_translation_m > 0, "mapping.keyframes.min_translation_m must be > 0");
  JR_CHECK(min_rotation_deg > 0, "mapping.keyframes.min_rotation_deg must be > 0");
}

void MappingOptions::Check() const {
  keyframes.Check();
  JR_CHECK(local_keyframes >= 1, "mapping.local_keyframes must be >= 1");
}

void Map::RemovePoints(const std::vector<LandmarkId>& ids) {
  const std::set<LandmarkId> gone(ids.begin(), ids.end());
  for (LandmarkId id : gone) points_.erase(id);
  for (Keyframe& kf : keyframes_) {
    for (LandmarkId& l : kf.point_landmark) {
      if (gone.count(l)) l = -1;
    }
    for (KeyframeSegment& s : kf.segments) {
      std::erase_if(s.point_ids, [&](LandmarkId l) { return gone.count(l) > 0; });
    }
  }
}

void Map::RemovePlanes(const std::vector<LandmarkId>& ids) {
  const std::set<LandmarkId> gone(ids.begin(), ids.end());
  for (LandmarkId id : gone) planes_.erase(id);
  for (Keyframe& kf : keyframes_) {
    for (LandmarkId& l : kf.plane_landmark) {
      if (gone.count(l)) l = -1;
    }
    for (KeyframeSegment& s : kf.segments) {
      std::erase_if(s.plane_ids, [&](LandmarkId l) { return gone.count(l) > 0; });
    }
  }
}

bool NeedsKeyframe(const Map& map, const Rigid3& map_from_camera,
                   const KeyframePolicyOptions& options) {
  const double max_rot = options.min_rotation_deg * M_PI / 180.0;
  for (const Keyframe& kf : map.keyframes()) {
    const Rigid3 delta = kf.map_from_camera.Inverse() * map_from_camera;
    if (delta.translation.norm() <= options.min_translation_m && RotationAngle(delta) <= max_rot) {
      return false;  // close to an existing keyframe in both translation and rotation
    }
  }
  return true;
}

namespace {

// in.depth on the pixels of the frame segments that are this map's (their plane is classified to
// it, or at least half of their points are), 0 elsewhere: what the map saw of itself, cropped to
// the bounding box of those pixels with depth > 0 (Keyframe::image_origin). Empty when the frame
// has no segment labels of the depth's size or the map has no such pixel.
struct OwnDepth {
  cv::Mat depth;  // CV_32F, the crop
  cv::Rect box;   // the crop's place in the frame
};

OwnDepth MapDepth(const FrameFeatures& f, const MapUpdateInput& in) {
  JR_CHECK(in.depth.type() == CV_32F, "UpdateMap: depth must be CV_32F, got type ",
           in.depth.type());
  JR_CHECK(in.image.empty() || (in.image.type() == CV_8U && in.image.size() == in.depth.size()),
           "UpdateMap: the image must be CV_8U of the depth's size (got type ", in.image.type(),
           ", ", in.image.cols, "x", in.image.rows, " for depth ", in.depth.cols, "x",
           in.depth.rows, ")");
  OwnDepth own;
  if (f.segment_labels.size() != in.depth.size() || f.segment_labels.type() != CV_32S) {
    return own;
  }
  const std::unordered_set<int> points(in.points.begin(), in.points.end());
  const std::unordered_set<int> planes(in.planes.begin(), in.planes.end());
  std::vector<char> mine(f.segments.size(), 0);
  for (size_t s = 0; s < f.segments.size(); ++s) {
    const Segment& seg = f.segments[s];
    size_t n = 0;
    for (int p : seg.points) n += points.count(p);
    mine[s] = (seg.plane >= 0 && planes.count(seg.plane)) || (n > 0 && 2 * n >= seg.points.size());
  }
  // The box of the kept pixels, found in the same pass (no mask pass, no point list).
  int u0 = in.depth.cols, v0 = in.depth.rows, u1 = -1, v1 = -1;
  cv::Mat full(in.depth.size(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < full.rows; ++v) {
    const int* lab = f.segment_labels.ptr<int>(v);
    const float* z = in.depth.ptr<float>(v);
    float* o = full.ptr<float>(v);
    for (int u = 0; u < full.cols; ++u) {
      const int s = lab[u];
      if (s >= 0 && static_cast<size_t>(s) < mine.size() && mine[static_cast<size_t>(s)] &&
          z[u] > 0.0f) {  // false for NaN too
        o[u] = z[u];
        u0 = std::min(u0, u);
        u1 = std::max(u1, u);
        v0 = std::min(v0, v);
        v1 = v;
      }
    }
  }
  if (u1 < 0) return own;
  own.box = cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  own.depth = full(own.box).clone();
  return own;
}

}  // namespace

MapUpdateResult UpdateMap(Map* map, const MapUpdateInput& in, const MappingOptions& options) {
  JR_CHECK(map && in.features && in.camera, "UpdateMap: null input");
  MapUpdateResult r;
  if (!in.force_keyframe && !NeedsKeyframe(*map, in.map_from_camera, options.keyframes)) return r;
  const FrameFeatures& f = *in.features;
  const Rigid3& T = in.map_from_camera;
  const Eigen::Matrix3d R = T.R();

  Keyframe kf;
  kf.id = map->NextKeyframeId();
  kf.frame = in.frame;
  kf.timestamp = in.timestamp;
  kf.map_from_camera = T;
  if (!in.depth.empty()) {
    OwnDepth own = MapDepth(f, in);
    if (!own.depth.empty()) {
      kf.depth = std::move(own.depth);
      if (!in.image.empty()) kf.image = in.image(own.box).clone();
      kf.image_origin = own.box.tl();
    }
  }

  std::unordered_map<int, LandmarkId> point_match, plane_match;
  for (const auto& m : in.point_matches) {
    if (map->points().count(m.landmark)) point_match[m.measurement] = m.landmark;
  }
  for (const auto& m : in.plane_matches) {
    if (map->planes().count(m.landmark)) plane_match[m.measurement] = m.landmark;
  }

  std::unordered_map<int, LandmarkId> landmark_of_point, landmark_of_plane;  // frame index -> id
  std::set<LandmarkId> used;  // one measurement per landmark per keyframe
  std::vector<cv::Mat> rows;
  for (int i : in.points) {
    JR_CHECK(i >= 0 && i < static_cast<int>(f.points.size()), "UpdateMap: bad point index");
    const PointMeasurement& pm = f.points[static_cast<size_t>(i)];
    const int local = static_cast<int>(kf.points.size());
    LandmarkId lid = -1;
    auto it = point_match.find(i);
    if (it != point_match.end() && !used.count(it->second)) {
      lid = it->second;
      map->mutable_points()[lid].observations.push_back({kf.id, local});
      ++r.new_observations;
    } else if (pm.has_depth) {
      MapPoint lm;
      lm.id = map->NewLandmarkId();
      lm.p_in_map = T * pm.p_in_camera;
      lm.descriptor = f.descriptors.row(i).clone();
      lm.observations.push_back({kf.id, local});
      lm.first_frame = in.frame;
      lm.u = pm.uv.x();
      lm.v = pm.uv.y();
      lid = lm.id;
      map->mutable_points()[lid] = std::move(lm);
      ++r.new_points;
    }
    if (lid >= 0) {
      used.insert(lid);
      landmark_of_point[i] = lid;
    }
    kf.points.push_back(pm);
    kf.point_landmark.push_back(lid);
    rows.push_back(f.descriptors.row(i));
  }
  if (!rows.empty()) cv::vconcat(rows, kf.descriptors);

  for (int i : in.planes) {
    JR_CHECK(i >= 0 && i < static_cast<int>(f.planes.size()), "UpdateMap: bad plane index");
    const PlaneMeasurement& pm = f.planes[static_cast<size_t>(i)];
    const int local = static_cast<int>(kf.planes.size());
    LandmarkId lid;
    auto it = plane_match.find(i);
    if (it != plane_match.end() && !used.count(-2 - it->second)) {
      lid = it->second;
      map->mutable_planes()[lid].observations.push_back({kf.id, local});
      ++r.new_observations;
    } else {
      MapPlane lm;
      lm.id = map->NewLandmarkId();
      lm.normal = (R * pm.normal).normalized();
      lm.d = pm.d - lm.normal.dot(T.translation);
      lm.observations.push_back({kf.id, local});
      lm.first_frame = in.frame;
      if (pm.centroid.z() > 1e-6) {
        const Eigen::Vector2d uv = in.camera->Project(pm.centroid);
        lm.u = uv.x();
        lm.v = uv.y();
      }
      lid = lm.id;
      map->mutable_planes()[lid] = std::move(lm);
      ++r.new_planes;
    }
    used.insert(-2 - lid);
    landmark_of_plane[i] = lid;
    kf.planes.push_back(pm);
    kf.plane_landmark.push_back(lid);
  }

  // Keyframe segments: the frame segments that gave this map measurements.
  for (size_t s = 0; s < f.segments.size(); ++s) {
    const Segment& seg = f.segments[s];
    KeyframeSegment ks;
    for (int p : seg.points) {
      auto it = landmark_of_point.find(p);
      if (it != landmark_of_point.end()) ks.point_ids.push_back(it->second);
    }
    if (seg.plane >= 0) {
      auto it = landmark_of_plane.find(seg.plane);
      if (it != landmark_of_plane.end()) ks.plane_ids.push_back(it->second);
    }
    if (ks.point_ids.empty() && ks.plane_ids.empty()) continue;
    std::sort(ks.point_ids.begin(), ks.point_ids.end());
    ks.point_ids.erase(std::unique(ks.point_ids.begin(), ks.point_ids.end()), ks.point_ids.end());
    ks.id = map->NewSegmentId();
    ks.vlad = seg.vlad;
    kf.segments.push_back(std::move(ks));
  }

  r.keyframe_added = true;
  r.keyframe = kf.id;
  map->mutable_keyframes().push_back(std::move(kf));
  return r;
}

LandmarkSet BuildLandmarkSet(const Map& map, int last_n) {
  LandmarkSet set;
  const auto& kfs = map.keyframes();
  const size_t first =
      last_n <= 0 ? 0 : kfs.size() - std::min(kfs.size(), static_cast<size_t>(last_n));
  std::set<LandmarkId> point_ids, plane_ids;
  if (last_n <= 0) {
    for (const auto& [id, p] : map.points()) point_ids.insert(id);
    for (const auto& [id, p] : map.planes()) plane_ids.insert(id);
  } else {
    for (size_t k = first; k < kfs.size(); ++k) {
      for (LandmarkId l : kfs[k].point_landmark) {
        if (l >= 0 && map.points().count(l)) point_ids.insert(l);
      }
      for (LandmarkId l : kfs[k].plane_landmark) {
        if (l >= 0 && map.planes().count(l)) plane_ids.insert(l);
      }
    }
  }
  std::vector<cv::Mat> rows;
  for (LandmarkId id : point_ids) {
    const MapPoint& p = map.points().at(id);
    set.points.push_back({id, p.p_in_map});
    rows.push_back(p.descriptor);
  }
  if (!rows.empty()) {
    cv::vconcat(rows, set.descriptors);
  } else {
    set.descriptors.create(0, 128, CV_32F);
  }
  for (LandmarkId id : plane_ids) {
    const MapPlane& p = map.planes().at(id);
    set.planes.push_back({id, p.normal, p.d});
  }
  for (size_t k = first; k < kfs.size(); ++k) {
    for (const KeyframeSegment& s : kfs[k].segments) {
      MapSegment ms;
      ms.id = s.id;
      for (LandmarkId l : s.point_ids) {
        if (point_ids.count(l)) ms.point_ids.push_back(l);
      }
      for (LandmarkId l : s.plane_ids) {
        if (plane_ids.count(l)) ms.plane_ids.push_back(l);
      }
      if (ms.point_ids.empty() && ms.plane_ids.empty()) continue;
      ms.vlad = s.vlad;
      set.segments.push_back(std::move(ms));
    }
  }
  return set;
}

MapStats Stats(const Map& map) {
  return {static_cast<int>(map.keyframes().size()), static_cast<int>(map.points().size()),
          static_cast<int>(map.planes().size())};
}

}  // namespace jr
