#include "eval/frontend_quality.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <unordered_map>

#include "core/error.h"
#include "eval/annotate.h"
#include "io/groundtruth.h"

namespace jr::eval {
namespace {

// The planar faces of a shape in its own frame (face_from_item), with half sizes.
struct LocalFace {
  Rigid3 face_from_item;
  Eigen::Vector2d half;
  const char* tag;
};

std::vector<LocalFace> PlanarFaces(const Shape& shape) {
  std::vector<LocalFace> out;
  const Eigen::Vector3d h = shape.size / 2.0;
  // A face frame with origin `c` and axes (x, y, z = outward normal), expressed in the item frame.
  auto face = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& x, const Eigen::Vector3d& y,
                  double hx, double hy, const char* tag) {
    Eigen::Matrix3d item_R_face;
    item_R_face.col(0) = x;
    item_R_face.col(1) = y;
    item_R_face.col(2) = x.cross(y);
    out.push_back({Rigid3(item_R_face, c).Inverse(), Eigen::Vector2d(hx, hy), tag});
  };
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  if (shape.type == Shape::Type::kQuad) {
    face(Eigen::Vector3d::Zero(), X, Y, h.x(), h.y(), "quad");
  } else if (shape.type == Shape::Type::kBox) {
    face(Z * h.z(), X, Y, h.x(), h.y(), "+z");
    face(-Z * h.z(), Y, X, h.y(), h.x(), "-z");
    face(X * h.x(), Y, Z, h.y(), h.z(), "+x");
    face(-X * h.x(), Z, Y, h.z(), h.y(), "-x");
    face(Y * h.y(), Z, X, h.z(), h.x(), "+y");
    face(-Y * h.y(), X, Z, h.x(), h.z(), "-y");
  }
  return out;
}

void AddFaces(const Shape& shape, const Rigid3& camera_from_item, int gt_id,
              const std::string& name, std::vector<TruePlane>* out) {
  for (const LocalFace& f : PlanarFaces(shape)) {
    TruePlane p;
    p.face_from_camera = f.face_from_item * camera_from_item.Inverse();
    const Rigid3 camera_from_face = p.face_from_camera.Inverse();
    p.normal = camera_from_face.R().col(2);
    p.d = -p.normal.dot(camera_from_face.translation);
    if (p.d < 0) {
      p.normal = -p.normal;
      p.d = -p.d;
    }
    p.gt_id = gt_id;
    p.name = name + "." + f.tag;
    p.half_size = f.half;
    out->push_back(p);
  }
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(std::fabs(a.dot(b)), 0.0, 1.0)) * 180.0 / M_PI;
}

// Largest minus smallest valid depth within the radius, or -1 when a pixel there has no depth or
// lies outside the image.
double DepthSpread(const cv::Mat& depth, int x, int y, int r) {
  if (x - r < 0 || y - r < 0 || x + r >= depth.cols || y + r >= depth.rows) return -1;
  float lo = 1e9f, hi = 0.f;
  for (int yy = y - r; yy <= y + r; ++yy) {
    const float* row = depth.ptr<float>(yy);
    for (int xx = x - r; xx <= x + r; ++xx) {
      if (!(row[xx] > 0.f)) return -1;
      lo = std::min(lo, row[xx]);
      hi = std::max(hi, row[xx]);
    }
  }
  return hi - lo;
}

double Bilinear(const cv::Mat& depth, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) return 0.0;
  const double ax = u - x0, ay = v - y0;
  return (1 - ax) * (1 - ay) * depth.at<float>(y0, x0) +
         ax * (1 - ay) * depth.at<float>(y0, x0 + 1) + (1 - ax) * ay * depth.at<float>(y0 + 1, x0) +
         ax * ay * depth.at<float>(y0 + 1, x0 + 1);
}

}  // namespace

void FrontendQualityOptions::Check() const {
  JR_CHECK(min_plane_fraction >= 0 && min_plane_fraction < 1,
           "FrontendQualityOptions.min_plane_fraction must be in [0, 1)");
  JR_CHECK(face_tolerance_m > 0 && face_margin_m >= 0,
           "FrontendQualityOptions.face_tolerance_m must be > 0 and face_margin_m >= 0");
  JR_CHECK(min_match_fraction > 0 && min_match_fraction <= 1,
           "FrontendQualityOptions.min_match_fraction must be in (0, 1]");
  JR_CHECK(min_object_pixels >= 1, "FrontendQualityOptions.min_object_pixels must be >= 1");
  JR_CHECK(pure_segment > 0 && pure_segment <= 1,
           "FrontendQualityOptions.pure_segment must be in (0, 1]");
  JR_CHECK(edge_radius_px >= 0 && edge_radius_px <= 50,
           "FrontendQualityOptions.edge_radius_px must be in [0, 50]");
  JR_CHECK(point_k_sigma > 0, "FrontendQualityOptions.point_k_sigma must be > 0");
  JR_CHECK(vlad_map_frames >= 1, "FrontendQualityOptions.vlad_map_frames must be >= 1");
}

std::vector<TruePlane> TruePlanesInCamera(const Scene& scene, const Rigid3& world_from_camera,
                                          const std::map<int, Rigid3>& world_from_object) {
  std::vector<TruePlane> out;
  const Rigid3 camera_from_world = world_from_camera.Inverse();
  for (size_t i = 0; i < scene.statics.size(); ++i) {
    AddFaces(scene.statics[i].shape, camera_from_world * scene.statics[i].world_from_item, 0,
             "static[" + std::to_string(i) + "]", &out);
  }
  for (const ObjectInstance& obj : scene.objects) {
    const auto pose = world_from_object.find(obj.id);
    const auto model = scene.models.find(obj.model);
    if (pose == world_from_object.end() || model == scene.models.end()) continue;
    AddFaces(model->second, camera_from_world * pose->second, obj.id,
             "object " + std::to_string(obj.id) + " (" + obj.name + ")", &out);
  }
  return out;
}

FrameQuality ScoreFrame(const FrameFeatures& features, const cv::Mat& clean_depth,
                        const cv::Mat& mask16, const Intrinsics& intrinsics,
                        const std::vector<TruePlane>& true_planes,
                        const std::vector<int>& moving_ids, const FrontendQualityOptions& options) {
  options.Check();
  JR_CHECK(clean_depth.type() == CV_32FC1 && mask16.type() == CV_16UC1 &&
               clean_depth.size() == mask16.size() && clean_depth.cols == intrinsics.width &&
               clean_depth.rows == intrinsics.height,
           "ScoreFrame: clean depth (CV_32F) and mask (CV_16U) must have the intrinsics' size");
  FrameQuality q;
  const FrameAnnotation ann = AnnotateFrame(features, mask16);
  const double image_px = static_cast<double>(clean_depth.total());

  // Planes: the face each inlier pixel's noise-free point lies on (the closest when several do).
  const size_t np = features.planes.size();
  std::vector<std::unordered_map<int, int>> face_votes(np);
  if (!features.plane_labels.empty() && np > 0) {
    for (int y = 0; y < clean_depth.rows; ++y) {
      const int32_t* lab = features.plane_labels.ptr<int32_t>(y);
      const float* z = clean_depth.ptr<float>(y);
      for (int x = 0; x < clean_depth.cols; ++x) {
        if (lab[x] < 0 || static_cast<size_t>(lab[x]) >= np || !(z[x] > 0.f)) continue;
        const Eigen::Vector3d p = intrinsics.Backproject(x, y, z[x]);
        int best = -1;
        double best_dist = options.face_tolerance_m;
        for (size_t f = 0; f < true_planes.size(); ++f) {
          const TruePlane& tp = true_planes[f];
          const double dist = std::fabs(tp.normal.dot(p) + tp.d);
          if (dist > best_dist) continue;
          const Eigen::Vector3d in_face = tp.face_from_camera * p;
          if (std::fabs(in_face.x()) > tp.half_size.x() + options.face_margin_m ||
              std::fabs(in_face.y()) > tp.half_size.y() + options.face_margin_m) {
            continue;
          }
          best = static_cast<int>(f);
          best_dist = dist;
        }
        ++face_votes[static_cast<size_t>(lab[x])][best];
      }
    }
  }
  for (size_t k = 0; k < np; ++k) {
    const PlaneMeasurement& pm = features.planes[k];
    PlaneScore s;
    s.plane = static_cast<int>(k);
    s.pixel_count = pm.pixel_count;
    s.image_fraction = pm.pixel_count / image_px;
    if (k < ann.planes.size()) {
      s.purity = ann.planes[k].purity;
      s.gt_id = ann.planes[k].gt_id;
    }
    int votes = 0, best_votes = 0, best_face = -1;
    for (const auto& [f, n] : face_votes[k]) {
      votes += n;
      if (f >= 0 && (n > best_votes || (n == best_votes && f < best_face))) {
        best_votes = n;
        best_face = f;
      }
    }
    s.match_fraction = votes ? static_cast<double>(best_votes) / votes : 0.0;
    int second_votes = 0;
    for (const auto& [f, n] : face_votes[k]) {
      if (f < 0) {
        s.no_face_fraction = votes ? static_cast<double>(n) / votes : 0.0;
      } else if (f != best_face && n > second_votes) {
        second_votes = n;
        s.second_name = true_planes[static_cast<size_t>(f)].name;
        s.second_fraction = static_cast<double>(n) / votes;
      }
    }
    if (best_face >= 0 && s.match_fraction >= options.min_match_fraction) {
      const TruePlane& tp = true_planes[static_cast<size_t>(best_face)];
      s.true_plane = best_face;
      s.true_name = tp.name;
      s.normal_error_deg = AngleDeg(pm.normal, tp.normal);
      // Both are oriented towards the camera (d > 0), so the offsets compare directly.
      s.offset_error_m = std::fabs(pm.d - tp.d);
      s.centroid_error_m = std::fabs(tp.normal.dot(pm.centroid) + tp.d);
    }
    q.planes.push_back(s);
  }

  // Moving objects: visible pixels covered by pure segments of the same id.
  for (int id : moving_ids) {
    ObjectCoverage c;
    c.id = id;
    c.visible_pixels = cv::countNonZero(mask16 == id);
    if (c.visible_pixels < options.min_object_pixels) continue;
    c.coverage =
        PureCoverage(features.segment_labels, ann.segments, mask16, id, options.pure_segment);
    q.objects.push_back(c);
  }

  // 3D points against the noise-free depth at the keypoint, away from depth edges and holes.
  for (const PointMeasurement& p : features.points) {
    if (!p.has_depth) continue;
    ++q.points_3d;
    const int x = static_cast<int>(std::lround(p.uv.x())),
              y = static_cast<int>(std::lround(p.uv.y()));
    const double spread = DepthSpread(clean_depth, x, y, options.edge_radius_px);
    if (spread < 0) continue;
    const double z_true = Bilinear(clean_depth, p.uv.x(), p.uv.y());
    if (!(z_true > 0) || spread > options.edge_relative_jump * z_true) continue;
    ++q.points_scored;
    q.points_within +=
        std::fabs(p.p_in_camera.z() - z_true) <= options.point_k_sigma * DepthSigma(z_true);
  }
  return q;
}

QualitySummary Summarize(const std::vector<FrameQuality>& frames,
                         const FrontendQualityOptions& options) {
  QualitySummary s;
  s.frames = static_cast<int>(frames.size());
  double normal_sum = 0, offset_sum = 0, coverage_sum = 0, rank_sum = 0, db_sum = 0, ms_sum = 0;
  int hit1 = 0, hit3 = 0, hit5 = 0;
  for (const FrameQuality& f : frames) {
    for (const PlaneScore& p : f.planes) {
      s.purity_min_all = std::min(s.purity_min_all, p.purity);
      if (p.image_fraction < options.min_plane_fraction) continue;
      ++s.big_planes;
      s.purity_min = std::min(s.purity_min, p.purity);
      if (p.true_plane < 0) continue;
      ++s.big_planes_matched;
      normal_sum += p.normal_error_deg;
      offset_sum += p.offset_error_m;
      s.normal_error_max_deg = std::max(s.normal_error_max_deg, p.normal_error_deg);
      s.offset_error_max_m = std::max(s.offset_error_max_m, p.offset_error_m);
      s.centroid_error_max_m = std::max(s.centroid_error_max_m, p.centroid_error_m);
    }
    for (const ObjectCoverage& c : f.objects) {
      ++s.object_frames;
      coverage_sum += c.coverage;
      s.coverage_min = std::min(s.coverage_min, c.coverage);
    }
    s.points_scored += f.points_scored;
    s.points_within += f.points_within;
    s.vlad_queries += f.vlad_queries;
    hit1 += f.vlad_hit1;
    hit3 += f.vlad_hit3;
    hit5 += f.vlad_hit5;
    rank_sum += f.vlad_rank_sum;
    db_sum += f.vlad_db_sum;
    ms_sum += f.plane_ms;
    s.plane_ms_max = std::max(s.plane_ms_max, f.plane_ms);
  }
  if (s.big_planes_matched > 0) {
    s.normal_error_mean_deg = normal_sum / s.big_planes_matched;
    s.offset_error_mean_m = offset_sum / s.big_planes_matched;
  }
  if (s.object_frames > 0) s.coverage_mean = coverage_sum / s.object_frames;
  if (s.points_scored > 0)
    s.point_fraction = static_cast<double>(s.points_within) / s.points_scored;
  if (s.vlad_queries > 0) {
    s.recall1 = static_cast<double>(hit1) / s.vlad_queries;
    s.recall3 = static_cast<double>(hit3) / s.vlad_queries;
    s.recall5 = static_cast<double>(hit5) / s.vlad_queries;
    s.vlad_mean_rank = rank_sum / s.vlad_queries;
    s.vlad_mean_db = db_sum / s.vlad_queries;
  }
  if (s.frames > 0) s.plane_ms_mean = ms_sum / s.frames;
  s.pass_normal = s.normal_error_max_deg <= options.max_normal_deg;
  s.pass_offset = s.offset_error_max_m <= options.max_offset_m;
  s.pass_purity = s.purity_min >= options.min_purity;
  s.pass_coverage = s.coverage_min >= options.min_coverage;
  s.pass_points = s.point_fraction >= options.min_point_fraction;
  return s;
}

SequenceQuality ScoreSequence(const Scene& scene, const Sequence& noisy, const Sequence& clean,
                              const FrontendFn& frontend, const FrontendQualityOptions& options) {
  options.Check();
  JR_CHECK(noisy.NumFrames() == clean.NumFrames(), "ScoreSequence: ", noisy.dir().string(), " has ",
           noisy.NumFrames(), " frames but the noise-free ", clean.dir().string(), " has ",
           clean.NumFrames());
  const GroundTruth gt = LoadGroundTruth(noisy);
  JR_CHECK(gt.HasMasks(), "ScoreSequence: ", noisy.dir().string(), " has no instance masks");
  const Intrinsics& intr = noisy.info().intrinsics;
  std::vector<int> moving_ids;
  for (const ObjectInfo& o : noisy.info().objects) moving_ids.push_back(o.id);

  SequenceQuality out;
  out.name = scene.name;
  // The map: per earlier frame, its segments' VLADs and their (id, pure) annotation.
  struct MapSegment {
    std::vector<float> vlad;
    int id;
    bool pure;
  };
  std::vector<std::vector<MapSegment>> map_frames;
  for (int i = 0; i < noisy.NumFrames(); ++i) {
    JR_CHECK(gt.world_from_camera.size() > static_cast<size_t>(i) && gt.world_from_camera[i],
             "ScoreSequence: ", noisy.dir().string(), " has no ground-truth pose for frame ", i);
    std::map<int, Rigid3> world_from_object;
    for (const auto& [id, poses] : gt.world_from_object) {
      if (static_cast<size_t>(i) < poses.size() && poses[static_cast<size_t>(i)]) {
        world_from_object[id] = *poses[static_cast<size_t>(i)];
      }
    }
    const RgbdFrame frame = noisy.Load(i);
    const cv::Mat clean_depth = clean.Load(i).depth;
    const cv::Mat mask = gt.LoadMask(i, intr);
    double plane_ms = 0.0;
    const FrameFeatures f = frontend(frame, &plane_ms);
    FrameQuality q =
        ScoreFrame(f, clean_depth, mask, intr,
                   TruePlanesInCamera(scene, *gt.world_from_camera[i], world_from_object),
                   moving_ids, options);
    q.frame = i;
    q.plane_ms = plane_ms;

    const FrameAnnotation ann = AnnotateFrame(f, mask);
    std::vector<MapSegment> mine;
    for (size_t s = 0; s < f.segments.size(); ++s) {
      if (f.segments[s].vlad.empty()) continue;
      mine.push_back({f.segments[s].vlad, ann.segments[s].gt_id,
                      ann.segments[s].purity >= options.pure_segment});
    }
    // Queries: pure object segments of this frame against the map of earlier frames.
    std::vector<MapSegment> db;
    const size_t first = map_frames.size() > static_cast<size_t>(options.vlad_map_frames)
                             ? map_frames.size() - static_cast<size_t>(options.vlad_map_frames)
                             : 0;
    for (size_t m = first; m < map_frames.size(); ++m) {
      db.insert(db.end(), map_frames[m].begin(), map_frames[m].end());
    }
    for (const MapSegment& query : mine) {
      if (query.id <= 0 || !query.pure) continue;
      if (std::none_of(db.begin(), db.end(),
                       [&](const MapSegment& m) { return m.pure && m.id == query.id; })) {
        continue;
      }
      // Trying every segment costs db.size() registrations; the rank is what VLAD saves.
      std::vector<std::pair<double, int>> scored;
      for (size_t m = 0; m < db.size(); ++m) {
        const auto& a = query.vlad;
        const auto& b = db[m].vlad;
        double dot = 0.0;
        for (size_t t = 0; t < std::min(a.size(), b.size()); ++t) dot += a[t] * b[t];
        scored.push_back({-dot, static_cast<int>(m)});
      }
      std::sort(scored.begin(), scored.end());
      int rank = 0;
      for (size_t r = 0; r < scored.size(); ++r) {
        const MapSegment& m = db[static_cast<size_t>(scored[r].second)];
        if (m.pure && m.id == query.id) {
          rank = static_cast<int>(r) + 1;
          break;
        }
      }
      ++q.vlad_queries;
      q.vlad_hit1 += rank <= 1;
      q.vlad_hit3 += rank <= 3;
      q.vlad_hit5 += rank <= 5;
      q.vlad_rank_sum += rank;
      q.vlad_db_sum += static_cast<double>(db.size());
    }
    map_frames.push_back(std::move(mine));
    out.frames.push_back(std::move(q));
  }
  out.summary = Summarize(out.frames, options);
  return out;
}

Json ToJson(const SequenceQuality& q) {
  const QualitySummary& s = q.summary;
  Json j;
  j["scene"] = q.name;
  j["summary"] = {{"frames", s.frames},
                  {"big_planes", s.big_planes},
                  {"big_planes_matched", s.big_planes_matched},
                  {"normal_error_mean_deg", s.normal_error_mean_deg},
                  {"normal_error_max_deg", s.normal_error_max_deg},
                  {"offset_error_mean_m", s.offset_error_mean_m},
                  {"offset_error_max_m", s.offset_error_max_m},
                  {"centroid_error_max_m", s.centroid_error_max_m},
                  {"purity_min", s.purity_min},
                  {"purity_min_all_planes", s.purity_min_all},
                  {"object_frames", s.object_frames},
                  {"coverage_min", s.coverage_min},
                  {"coverage_mean", s.coverage_mean},
                  {"points_scored", s.points_scored},
                  {"points_within", s.points_within},
                  {"point_fraction", s.point_fraction},
                  {"vlad_queries", s.vlad_queries},
                  {"recall_at_1", s.recall1},
                  {"recall_at_3", s.recall3},
                  {"recall_at_5", s.recall5},
                  {"vlad_mean_rank", s.vlad_mean_rank},
                  {"vlad_mean_map_segments", s.vlad_mean_db},
                  {"plane_ms_mean", s.plane_ms_mean},
                  {"plane_ms_max", s.plane_ms_max},
                  {"pass",
                   {{"normal", s.pass_normal},
                    {"offset", s.pass_offset},
                    {"purity", s.pass_purity},
                    {"coverage", s.pass_coverage},
                    {"points", s.pass_points}}}};
  Json frames = Json::array();
  for (const FrameQuality& f : q.frames) {
    Json planes = Json::array();
    for (const PlaneScore& p : f.planes) {
      planes.push_back({{"plane", p.plane},
                        {"pixel_count", p.pixel_count},
                        {"image_fraction", p.image_fraction},
                        {"purity", p.purity},
                        {"gt_id", p.gt_id},
                        {"true_plane", p.true_name},
                        {"match_fraction", p.match_fraction},
                        {"second_face", p.second_name},
                        {"second_fraction", p.second_fraction},
                        {"no_face_fraction", p.no_face_fraction},
                        {"normal_error_deg", p.normal_error_deg},
                        {"offset_error_m", p.offset_error_m},
                        {"centroid_error_m", p.centroid_error_m}});
    }
    Json objects = Json::array();
    for (const ObjectCoverage& c : f.objects) {
      objects.push_back(
          {{"id", c.id}, {"visible_pixels", c.visible_pixels}, {"coverage", c.coverage}});
    }
    frames.push_back({{"frame", f.frame},
                      {"planes", planes},
                      {"objects", objects},
                      {"points_3d", f.points_3d},
                      {"points_scored", f.points_scored},
                      {"points_within", f.points_within},
                      {"vlad_queries", f.vlad_queries},
                      {"plane_ms", f.plane_ms}});
  }
  j["frames"] = frames;
  return j;
}

}  // namespace jr::eval
