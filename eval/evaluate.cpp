#include "eval/evaluate.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "eval/annotate.h"
#include "eval/classification.h"
#include "eval/hungarian.h"
#include "eval/stats.h"
#include "geometry/camera.h"

namespace jr::eval {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr int kGtUnknown = -2;  // a label whose frame has no ground-truth mask

std::string Fmt(double v, int prec = 6) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

// The ground-truth classes: 0 = static scene, then one per object model (instances of one model
// share its class, as the issue asks for classification).
struct Classes {
  std::vector<std::string> names = {"static"};
  std::map<int, int> class_of_instance;  // instance id -> class
  std::vector<std::vector<int>> instances_of_class = {{}};
  std::set<int> unknown_ids_seen;

  explicit Classes(const SequenceInfo& info) {
    for (const auto& o : info.objects) {
      const std::string model = o.model.empty() ? o.name : o.model;
      auto it = std::find(names.begin(), names.end(), model);
      int c = static_cast<int>(it - names.begin());
      if (it == names.end()) {
        names.push_back(model);
        instances_of_class.emplace_back();
      }
      class_of_instance[o.id] = c;
      instances_of_class[static_cast<size_t>(c)].push_back(o.id);
    }
  }
  int K() const { return static_cast<int>(names.size()); }
  // Class of a mask id; ids the sequence does not declare count as static (and are reported).
  int Of(int mask_id) {
    if (mask_id <= 0) return 0;
    auto it = class_of_instance.find(mask_id);
    if (it != class_of_instance.end()) return it->second;
    unknown_ids_seen.insert(mask_id);
    return 0;
  }
};

// Frame index of each timestamp: the sequence frame with the nearest rgb timestamp within tol
// (one-to-one), -1 where none.
std::vector<int> MatchFrames(const std::vector<double>& stamps, const Sequence& seq, double tol) {
  std::vector<double> ft;
  ft.reserve(static_cast<size_t>(seq.NumFrames()));
  for (const auto& f : seq.frames()) ft.push_back(f.timestamp);
  std::vector<int> out(stamps.size(), -1);
  for (const auto& [i, j] : AssociateTimestamps(stamps, ft, tol)) out[i] = static_cast<int>(j);
  return out;
}

// Per frame pose of a trajectory after matching its timestamps to frames.
std::map<int, Rigid3> PosesByFrame(const std::vector<StampedPose>& traj, const Sequence& seq,
                                   double tol, int* unmatched) {
  std::vector<double> t;
  for (const auto& p : traj) t.push_back(p.timestamp);
  const std::vector<int> idx = MatchFrames(t, seq, tol);
  std::map<int, Rigid3> out;
  for (size_t i = 0; i < traj.size(); ++i) {
    if (idx[i] >= 0)
      out[idx[i]] = traj[i].pose;
    else if (unmatched)
      ++*unmatched;
  }
  return out;
}

// Pixel co-occurrence counts of (ground-truth id, run label id) in one frame.
struct Contingency {
  std::vector<std::pair<uint32_t, long long>> cells;  // key = gt << 16 | run
  long long Count(const std::function<bool(int gt, int run)>& pred) const {
    long long n = 0;
    for (const auto& [k, c] : cells) {
      if (pred(static_cast<int>(k >> 16), static_cast<int>(k & 0xffff))) n += c;
    }
    return n;
  }
};

Contingency CountPairs(const cv::Mat& gt, const cv::Mat& run) {
  Contingency out;
  uint32_t last = 0xffffffffu;
  long long* last_count = nullptr;
  for (int y = 0; y < gt.rows; ++y) {
    const uint16_t* g = gt.ptr<uint16_t>(y);
    const uint16_t* r = run.ptr<uint16_t>(y);
    for (int x = 0; x < gt.cols; ++x) {
      const uint32_t k = (static_cast<uint32_t>(g[x]) << 16) | r[x];
      if (k != last) {
        auto it = std::find_if(out.cells.begin(), out.cells.end(),
                               [k](const auto& c) { return c.first == k; });
        if (it == out.cells.end()) {
          out.cells.emplace_back(k, 0);
          it = out.cells.end() - 1;
        }
        last = k;
        last_count = &it->second;
      }
      ++*last_count;
    }
  }
  return out;
}

// The run's estimate of camera_from_map for map m, per frame.
std::map<int, Rigid3> CameraFromMap(const RunFolder& run, int m, const Sequence& seq, double tol) {
  std::map<int, Rigid3> out;
  if (m == 0) {
    if (!run.camera) return out;
    for (auto& [f, p] : PosesByFrame(*run.camera, seq, tol, nullptr)) out[f] = p.Inverse();
    return out;
  }
  auto it = run.objects.find(m);
  if (it == run.objects.end()) return out;
  return PosesByFrame(it->second, seq, tol, nullptr);
}

// Projection of a sum of rotation matrices onto SO(3): the chordal L2 mean.
Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  return svd.matrixU() * S * svd.matrixV().transpose();
}

double Rms(const std::vector<double>& v) { return v.empty() ? kNaN : ComputeStats(v).rmse; }

class Evaluator {
 public:
  Evaluator(const RunFolder& run, const Sequence& seq, const GroundTruth& gt,
            const EvalOptions& opt, const EvalImageSource& images)
      : run_(run), seq_(seq), gt_(gt), opt_(opt), images_(images), classes_(seq.info()) {
    synthetic_ = seq.info().has_sequence_json;
    tol_ = synthetic_ ? opt.synthetic_dt_s : opt.max_dt_s;
    n_frames_ = seq.NumFrames();
    if (!images_.gt_mask) {
      images_.gt_mask = [this](int f) { return gt_.LoadMask(f, seq_.info().intrinsics); };
    }
    if (!images_.run_labels) {
      images_.run_labels = [this](int f) {
        return ReadImageChecked(run_.label_images.at(f), CV_16UC1, seq_.info().intrinsics);
      };
    }
  }

  EvalResult Run() {
    CheckChecksum();
    map_ids_ = run_.MapIds();
    ScanFrames();
    AssignMaps();
    ComputeOnsets();
    Json m = Json::object();
    m["format"] = "jointrecon-metrics/1";
    m["run"] = run_.dir.string();
    m["sequence"] = {
        {"path", seq_.dir().string()}, {"frames", n_frames_}, {"synthetic", synthetic_}};
    m["camera"] = CameraMetrics();
    m["classification"] = ClassificationMetrics();
    m["objects"] = ObjectMetrics();
    m["maps"] = MapMetrics();
    m["runtime"] = RuntimeMetrics();
    m["assignment"] = AssignmentJson();
    for (const auto& w : run_.warnings) Warn(w);
    if (!classes_.unknown_ids_seen.empty()) {
      std::string ids;
      for (int id : classes_.unknown_ids_seen) ids += " " + std::to_string(id);
      Warn("ground-truth masks hold ids the sequence does not declare (counted as static):" + ids);
    }
    res_.metrics = std::move(m);
    res_.metrics["warnings"] = res_.warnings;
    res_.metrics["scorable"] = res_.scorable;
    return std::move(res_);
  }

 private:
  void Warn(const std::string& w) { res_.warnings.push_back(w); }

  void CheckChecksum() {
    if (!opt_.verify_checksum) return;
    if (!run_.config || !run_.config->contains("sequence")) {
      if (run_.config)
        Warn("config.json has no \"sequence\" entry: the sequence checksum was not verified");
      return;
    }
    const Json& s = (*run_.config)["sequence"];
    const std::string where = (run_.dir / "config.json").string() + ": sequence.checksum";
    JR_CHECK(s.is_object() && s.contains("checksum") && s["checksum"].is_string(), where,
             ": expected a string");
    const std::string want = s["checksum"].get<std::string>();
    const std::string have = seq_.Checksum();
    JR_CHECK(want == have, where, ": the run was made on a different sequence (run has ", want,
             ", ", seq_.dir().string(), " has ", have, ")");
  }

  // One pass over the frames: ground-truth mask per frame, from which come the visible pixel
  // count of each instance, the ground-truth id of each label and landmark, and the pixel
  // co-occurrence with the run's label images.
  void ScanFrames() {
    const bool have_masks = gt_.HasMasks();
    const std::vector<LabelRow>* labels = run_.labels ? &*run_.labels : nullptr;
    if (labels) {
      label_gt_.assign(labels->size(), kGtUnknown);
      label_boundary_.assign(labels->size(), 0);
      label_frame_begin_.assign(static_cast<size_t>(n_frames_) + 1, labels->size());
      for (size_t i = labels->size(); i-- > 0;) {
        const int f = (*labels)[i].frame;
        JR_CHECK(f < n_frames_, (run_.dir / "labels.csv").string(), ": frame ", f,
                 " but the sequence has ", n_frames_, " frames");
        label_frame_begin_[static_cast<size_t>(f)] = i;
      }
      for (int f = n_frames_ - 1; f >= 0; --f) {
        label_frame_begin_[static_cast<size_t>(f)] =
            std::min(label_frame_begin_[static_cast<size_t>(f)],
                     label_frame_begin_[static_cast<size_t>(f) + 1]);
      }
    }
    std::vector<std::vector<size_t>> landmarks_in_frame(static_cast<size_t>(n_frames_));
    if (run_.landmarks) {
      landmark_gt_.assign(run_.landmarks->size(), kGtUnknown);
      landmark_boundary_.assign(run_.landmarks->size(), 0);
      for (size_t i = 0; i < run_.landmarks->size(); ++i) {
        const int f = (*run_.landmarks)[i].first_frame;
        JR_CHECK(f < n_frames_, (run_.dir / "landmarks.csv").string(), ": first_frame ", f,
                 " but the sequence has ", n_frames_, " frames");
        landmarks_in_frame[static_cast<size_t>(f)].push_back(i);
      }
    }
    for (const auto& [f, p] : run_.label_images) {
      JR_CHECK(f < n_frames_, p.string(), ": frame ", f, " but the sequence has ", n_frames_,
               " frames");
    }
    if (!have_masks) return;
    masks_scanned_ = true;
    visible_px_.assign(static_cast<size_t>(n_frames_), {});
    std::vector<int> hist(65536, 0);
    const int r = opt_.boundary_radius_px;
    for (int f = 0; f < n_frames_; ++f) {
      if (gt_.mask_paths[static_cast<size_t>(f)].empty()) continue;
      const cv::Mat mask = images_.gt_mask(f);
      ++frames_with_mask_;
      has_mask_.insert(f);
      std::fill(hist.begin(), hist.end(), 0);
      // Run-length counting: masks are piecewise constant, so this is a compare per pixel and
      // an add per run rather than a dependent increment per pixel.
      for (int y = 0; y < mask.rows; ++y) {
        const uint16_t* row = mask.ptr<uint16_t>(y);
        int start = 0;
        for (int x = 1; x < mask.cols; ++x) {
          if (row[x] != row[start]) {
            hist[row[start]] += x - start;
            start = x;
          }
        }
        if (mask.cols > 0) hist[row[start]] += mask.cols - start;
      }
      for (const auto& [id, _] : classes_.class_of_instance) {
        visible_px_[static_cast<size_t>(f)][id] = hist[static_cast<size_t>(id)];
      }
      for (int id = 1; id < 65536; ++id) {
        if (hist[static_cast<size_t>(id)] > 0) classes_.Of(id);
      }
      if (labels) {
        for (size_t i = label_frame_begin_[static_cast<size_t>(f)];
             i < label_frame_begin_[static_cast<size_t>(f) + 1]; ++i) {
          const LabelRow& l = (*labels)[i];
          const int id = MaskIdAt(mask, l.u, l.v);
          JR_CHECK(id >= 0, (run_.dir / "labels.csv").string(), ": frame ", f, ": point (", l.u,
                   ", ", l.v, ") lies outside the ", mask.cols, "x", mask.rows, " image");
          label_gt_[i] = id;
          label_boundary_[i] = NearMaskBoundary(mask, static_cast<int>(std::floor(l.u + 0.5)),
                                                static_cast<int>(std::floor(l.v + 0.5)), r);
        }
      }
      for (size_t i : landmarks_in_frame[static_cast<size_t>(f)]) {
        const LandmarkRow& l = (*run_.landmarks)[i];
        const int id = MaskIdAt(mask, l.u, l.v);
        JR_CHECK(id >= 0, (run_.dir / "landmarks.csv").string(), ": landmark ", l.landmark, " at (",
                 l.u, ", ", l.v, ") lies outside the image");
        landmark_gt_[i] = id;
        landmark_boundary_[i] = NearMaskBoundary(mask, static_cast<int>(std::floor(l.u + 0.5)),
                                                 static_cast<int>(std::floor(l.v + 0.5)), r);
      }
      if (opt_.mask_iou && run_.label_images.count(f)) {
        const cv::Mat lab = images_.run_labels(f);
        JR_CHECK(lab.type() == CV_16UC1 && lab.size() == mask.size(),
                 run_.label_images.at(f).string(),
                 ": label image must be 16-bit of the mask's size ", mask.cols, "x", mask.rows);
        contingency_[f] = CountPairs(mask, lab);
      }
    }
  }

  // Maps <-> classes by maximum overlap of labelled points (pixels of the label images when the
  // run has no labels.csv), Hungarian. Zero-overlap pairs are left unassigned.
  void AssignMaps() {
    const size_t nm = map_ids_.size(), k = static_cast<size_t>(classes_.K());
    std::vector<std::vector<double>> overlap(nm, std::vector<double>(k, 0.0));
    auto row_of = [&](int map) {
      auto it = std::lower_bound(map_ids_.begin(), map_ids_.end(), map);
      return (it != map_ids_.end() && *it == map) ? static_cast<int>(it - map_ids_.begin()) : -1;
    };
    bool any = false;
    if (run_.labels && masks_scanned_) {
      assignment_source_ = "labels.csv points";
      for (size_t i = 0; i < run_.labels->size(); ++i) {
        const int map = (*run_.labels)[i].map;
        if (map < 0 || label_gt_[i] == kGtUnknown || label_boundary_[i]) continue;
        overlap[static_cast<size_t>(row_of(map))][static_cast<size_t>(classes_.Of(label_gt_[i]))] +=
            1.0;
        any = true;
      }
    } else if (!contingency_.empty()) {
      assignment_source_ = "labels/*.png pixels";
      for (const auto& [f, ct] : contingency_) {
        for (const auto& [key, c] : ct.cells) {
          const int run_id = static_cast<int>(key & 0xffff), gt_id = static_cast<int>(key >> 16);
          if (run_id == 65535) continue;
          const int r = row_of(run_id);
          if (r < 0) {
            map_ids_.insert(std::lower_bound(map_ids_.begin(), map_ids_.end(), run_id), run_id);
            AssignMaps();  // restart with the complete map list
            return;
          }
          overlap[static_cast<size_t>(r)][static_cast<size_t>(classes_.Of(gt_id))] +=
              static_cast<double>(c);
          any = true;
        }
      }
    }
    map_class_.clear();
    class_map_.assign(k, -1);
    overlap_ = overlap;
    if (any) {
      const std::vector<int> a = SolveAssignmentMaxScore(overlap);
      for (size_t r = 0; r < nm; ++r) {
        if (a[r] >= 0 && overlap[r][static_cast<size_t>(a[r])] > 0) {
          map_class_[map_ids_[r]] = a[r];
          class_map_[static_cast<size_t>(a[r])] = map_ids_[r];
        }
      }
    } else {
      assignment_source_ = "none";
    }
    if (class_map_[0] < 0 && row_of(0) >= 0 && !map_class_.count(0)) {
      // Without labels nothing says otherwise: map 0 is the static map by the contract.
      map_class_[0] = 0;
      class_map_[0] = 0;
      if (!any) Warn("no labels to assign maps to ground truth: map 0 taken as the static scene");
    }
    if (!any && map_ids_.size() > 1)
      Warn("no labels: object maps are not assigned, object metrics are null");
  }

  // Per instance: the first frame in which it is visible with enough pixels and has moved since
  // its first ground-truth pose by more than max(min_motion, k sigma_Z at its depth) or the
  // rotation threshold. Before that frame no method can know it is an object.
  void ComputeOnsets() {
    for (const auto& [id, poses] : gt_.world_from_object) {
      std::optional<Rigid3> start;
      for (int f = 0; f < n_frames_ && f < static_cast<int>(poses.size()); ++f) {
        const auto& wfo = poses[static_cast<size_t>(f)];
        if (!wfo) continue;
        if (!start) start = *wfo;
        const auto& wfc = gt_.world_from_camera[static_cast<size_t>(f)];
        if (!wfc || !masks_scanned_) continue;
        const int px = Visible(f, id);
        if (px < opt_.min_visible_pixels) continue;
        const double depth = std::max(0.0, (wfc->Inverse() * *wfo).translation.z());
        const double thresh =
            std::max(opt_.min_motion_m, opt_.motion_sigma_factor * DepthSigma(depth));
        const Rigid3 moved = start->Inverse() * *wfo;
        if ((wfo->translation - start->translation).norm() > thresh ||
            RotationAngle(moved) * kRadToDeg > opt_.min_rotation_deg) {
          onset_[id] = f;
          break;
        }
      }
    }
  }

  int Visible(int f, int id) const {
    if (!masks_scanned_ || f < 0 || f >= n_frames_) return 0;
    const auto& v = visible_px_[static_cast<size_t>(f)];
    auto it = v.find(id);
    return it == v.end() ? 0 : it->second;
  }
  // The onset of an instance, or n_frames_ when it never (detectably) moves.
  int Onset(int id) const {
    auto it = onset_.find(id);
    return it == onset_.end() ? n_frames_ : it->second;
  }

  Json CameraMetrics() {
    Json c = {{"ate_rmse_m", nullptr},
              {"ate_mean_m", nullptr},
              {"ate_median_m", nullptr},
              {"ate_max_m", nullptr},
              {"rpe_trans_rmse_m", nullptr},
              {"rpe_rot_rmse_deg", nullptr},
              {"rpe_delta_trans_rmse_m", nullptr},
              {"rpe_delta_rot_rmse_deg", nullptr},
              {"coverage", nullptr},
              {"lost_frames", nullptr},
              {"alignment", nullptr},
              {"keyframes_ate_rmse_m", nullptr}};
    int gt_frames = 0;
    for (const auto& p : gt_.world_from_camera) gt_frames += p.has_value();
    if (run_.frames) {
      int lost = 0;
      for (const auto& r : *run_.frames) lost += r.status == FrameStatus::kLost;
      c["lost_frames"] = lost;
    } else {
      Warn("frames.csv missing: camera.lost_frames is null");
    }
    if (gt_frames == 0) {
      Warn("the sequence has no ground-truth camera poses: camera metrics are null");
      return c;
    }
    const int static_map = class_map_.empty() ? -1 : class_map_[0];
    c["map_id"] = static_map >= 0 ? Json(static_map) : Json(nullptr);
    std::vector<StampedPose> est;  // world_from_camera of the map assigned to the static scene
    if (static_map == 0 && run_.camera) {
      est = *run_.camera;
    } else if (static_map > 0 && run_.objects.count(static_map)) {
      for (const auto& p : run_.objects.at(static_map))
        est.push_back({p.timestamp, p.pose.Inverse()});
    } else {
      Warn("no trajectory for the map assigned to the static scene: camera metrics are null");
      return c;
    }
    if (est.empty()) {
      Warn("the static map's trajectory (camera.txt) has no poses: ATE and RPE are null");
      c["coverage"] = 0.0;
      return c;
    }
    const std::vector<PosePair> pairs = MatchCamera(est, "camera trajectory");
    c["coverage"] = static_cast<double>(pairs.size()) / gt_frames;
    c["matched_poses"] = pairs.size();
    const AteResult ate = ComputeAte(pairs, opt_.alignment);
    if (ate.success) {
      c["ate_rmse_m"] = ate.stats.rmse;
      c["ate_mean_m"] = ate.stats.mean;
      c["ate_median_m"] = ate.stats.median;
      c["ate_max_m"] = ate.stats.max;
      c["alignment"] = ate.alignment.ToJson();
      res_.scorable = true;
      std::ostringstream os;
      os << "frame,timestamp,ate_m\n";
      for (size_t i = 0; i < pairs.size(); ++i) {
        os << pairs[i].frame << "," << Fmt(pairs[i].timestamp) << "," << Fmt(ate.errors_m[i], 9)
           << "\n";
      }
      res_.side_files["camera.csv"] = os.str();
    } else {
      Warn("camera ATE: " + ate.reason);
    }
    const double scale = ate.success ? ate.alignment.scale : 1.0;
    const RpeResult rpe = ComputeRpe(pairs, 1, scale);
    if (rpe.success) {
      c["rpe_trans_rmse_m"] = rpe.trans_m.rmse;
      c["rpe_rot_rmse_deg"] = rpe.rot_deg.rmse;
    } else {
      Warn("camera RPE: " + rpe.reason);
    }
    const int delta =
        opt_.rpe_delta_frames > 0
            ? opt_.rpe_delta_frames
            : std::max(1, static_cast<int>(std::lround(opt_.rpe_delta_s * seq_.info().fps)));
    c["rpe_delta_frames"] = delta;
    const RpeResult rpe_d = ComputeRpe(pairs, delta, scale);
    if (rpe_d.success) {
      c["rpe_delta_trans_rmse_m"] = rpe_d.trans_m.rmse;
      c["rpe_delta_rot_rmse_deg"] = rpe_d.rot_deg.rmse;
    } else {
      Warn("camera RPE over " + std::to_string(delta) + " frames: " + rpe_d.reason);
    }
    auto kf = run_.keyframes.find(static_map);
    if (kf != run_.keyframes.end() && !kf->second.empty()) {
      // keyframes/<map>.txt holds map_from_camera for every map, so it is scored as is.
      const AteResult k =
          ComputeAte(MatchCamera(kf->second, "keyframes/" + std::to_string(static_map) + ".txt"),
                     opt_.alignment);
      if (k.success) {
        c["keyframes_ate_rmse_m"] = k.stats.rmse;
        c["keyframes"] = k.stats.n;
      } else {
        Warn("keyframe ATE: " + k.reason);
      }
    } else {
      Warn("no keyframes file for the static map: camera.keyframes_ate_rmse_m is null");
    }
    return c;
  }

  // Estimated world_from_camera poses paired with ground truth. Synthetic sequences: by frame
  // (identical timestamps). Recorded ones: against groundtruth.txt's own samples within max_dt,
  // as TUM's evaluate_ate.py; frame indices by matching the sequence's rgb stamps.
  std::vector<PosePair> MatchCamera(const std::vector<StampedPose>& est, const std::string& what) {
    std::vector<PosePair> pairs;
    if (synthetic_) {
      std::vector<double> t;
      for (const auto& p : est) t.push_back(p.timestamp);
      const std::vector<int> idx = MatchFrames(t, seq_, tol_);
      for (size_t i = 0; i < est.size(); ++i) {
        if (idx[i] < 0 || !gt_.world_from_camera[static_cast<size_t>(idx[i])]) continue;
        pairs.push_back({idx[i], est[i].timestamp,
                         *gt_.world_from_camera[static_cast<size_t>(idx[i])], est[i].pose});
      }
    } else {
      const auto raw = ReadTumTrajectory(seq_.dir() / "groundtruth.txt");
      pairs = AssociateTrajectories(raw, est, tol_);
      std::vector<double> t;
      for (const auto& p : pairs) t.push_back(p.timestamp);
      const std::vector<int> idx = MatchFrames(t, seq_, tol_);
      for (size_t i = 0; i < pairs.size(); ++i) pairs[i].frame = idx[i];
    }
    JR_CHECK(!pairs.empty(), what, ": none of its ", est.size(), " timestamps (",
             Fmt(est.front().timestamp), " .. ", Fmt(est.back().timestamp),
             ") matches a ground-truth pose of ", seq_.dir().string(), " within ", tol_, " s");
    if (pairs.size() < est.size()) {
      Warn(what + ": " + std::to_string(est.size() - pairs.size()) + " of " +
           std::to_string(est.size()) + " poses have no ground truth and are not scored");
    }
    return pairs;
  }

  // Column of a labelled map in the confusion matrix.
  int PredictedColumn(int map) const {
    if (map < 0) return classes_.K();
    auto it = map_class_.find(map);
    return it == map_class_.end() ? classes_.K() + 1 : it->second;
  }

  Json ClassificationMetrics() {
    Json c = {{"accuracy", nullptr},      {"object_precision", nullptr},
              {"object_recall", nullptr}, {"object_f1", nullptr},
              {"mcc", nullptr},           {"n_points", nullptr},
              {"confusion", nullptr}};
    class_f1_.assign(static_cast<size_t>(classes_.K()), kNaN);
    if (!run_.labels) {
      Warn("labels.csv missing: classification metrics are null");
      return c;
    }
    if (!masks_scanned_) {
      Warn("the sequence has no ground-truth masks: classification metrics are null");
      return c;
    }
    ConfusionMatrix total(classes_.names), boundary(classes_.names);
    std::ostringstream per_frame;
    per_frame << "frame,n_points,accuracy,object_f1\n";
    long long unknown = 0, before_onset = 0;
    const auto& labels = *run_.labels;
    for (int f = 0; f < n_frames_; ++f) {
      const size_t b = label_frame_begin_[static_cast<size_t>(f)],
                   e = label_frame_begin_[static_cast<size_t>(f) + 1];
      if (b == e) continue;
      ConfusionMatrix frame(classes_.names);
      for (size_t i = b; i < e; ++i) {
        if (label_gt_[i] == kGtUnknown) {
          ++unknown;
          continue;
        }
        const int gt_class = classes_.Of(label_gt_[i]);
        int col = PredictedColumn(labels[i].map);
        if (gt_class > 0 && f < Onset(label_gt_[i]) && (col == 0 || col == gt_class)) {
          if (col == 0) ++before_onset;
          col = gt_class;  // not yet knowable: static or its own map are both right
        }
        (label_boundary_[i] ? boundary : frame).Add(gt_class, col);
      }
      total.Add(frame);
      const ClassificationScores s = ScoreConfusion(frame);
      if (s.n > 0)
        per_frame << f << "," << s.n << "," << Fmt(s.accuracy) << "," << Fmt(s.object_f1) << "\n";
    }
    if (unknown > 0)
      Warn(std::to_string(unknown) +
           " labelled points lie in frames without a mask and are not scored");
    const ClassificationScores s = ScoreConfusion(total);
    c["n_points"] = s.n;
    c["confusion"] = total.ToJson();
    c["boundary"] = {{"radius_px", opt_.boundary_radius_px},
                     {"n_points", boundary.Total()},
                     {"accuracy", NumberOrNull(ScoreConfusion(boundary).accuracy)},
                     {"confusion", boundary.ToJson()}};
    c["static_before_onset"] = before_onset;
    if (s.n == 0) {
      Warn("no scorable labelled point: classification metrics are null");
      return c;
    }
    c["accuracy"] = NumberOrNull(s.accuracy);
    c["object_precision"] = NumberOrNull(s.object_precision);
    c["object_recall"] = NumberOrNull(s.object_recall);
    c["object_f1"] = NumberOrNull(s.object_f1);
    c["mcc"] = NumberOrNull(s.mcc);
    Json per_class = Json::array();
    for (int k = 0; k < classes_.K(); ++k) {
      per_class.push_back({{"class", classes_.names[static_cast<size_t>(k)]},
                           {"precision", NumberOrNull(s.class_precision[static_cast<size_t>(k)])},
                           {"recall", NumberOrNull(s.class_recall[static_cast<size_t>(k)])},
                           {"f1", NumberOrNull(s.class_f1[static_cast<size_t>(k)])}});
    }
    c["per_class"] = per_class;
    class_f1_ = s.class_f1;
    res_.side_files["classification.csv"] = per_frame.str();
    res_.scorable = true;
    return c;
  }

  // IoU of class c against map m in frame f from the pixel co-occurrence counts (NaN: empty union).
  // Pixels of an object before its onset that the run labels static or as the object's own map
  // are left out, as in the classification: no method can know yet which they are.
  double FrameIou(int f, const Contingency& ct, int c, int m) {
    long long inter = 0, gt_n = 0, run_n = 0;
    for (const auto& [key, n] : ct.cells) {
      const int gt_id = static_cast<int>(key >> 16), run_id = static_cast<int>(key & 0xffff);
      const int gt_class = classes_.Of(gt_id);
      if (gt_class > 0 && f < Onset(gt_id) &&
          (run_id == class_map_[0] || run_id == class_map_[static_cast<size_t>(gt_class)])) {
        continue;
      }
      const bool in_gt = gt_class == c;
      const bool in_run = m >= 0 && run_id == m;
      gt_n += in_gt ? n : 0;
      run_n += in_run ? n : 0;
      inter += (in_gt && in_run) ? n : 0;
    }
    const long long uni = gt_n + run_n - inter;
    return uni > 0 ? static_cast<double>(inter) / static_cast<double>(uni) : kNaN;
  }

  // Mean IoU of class c and map m over frames with label images; also fills the side file.
  double MeanIou(int c, int m, const std::string& tag, std::ostringstream* os) {
    if (contingency_.empty()) return kNaN;
    double sum = 0.0;
    int n = 0;
    for (const auto& [f, ct] : contingency_) {
      const double iou = FrameIou(f, ct, c, m);
      if (!std::isfinite(iou)) continue;
      sum += iou;
      ++n;
      *os << f << "," << tag << "," << (m >= 0 ? std::to_string(m) : "") << "," << Fmt(iou) << "\n";
    }
    return n > 0 ? sum / n : kNaN;
  }

  Json ObjectMetrics() {
    Json out = Json::array();
    std::ostringstream pose_csv, iou_csv;
    pose_csv
        << "gt_id,map_id,frame,trans_err_m,rot_err_deg,trans_err_bestfit_m,rot_err_bestfit_deg\n";
    iou_csv << "frame,gt,map_id,iou\n";
    if (!run_.label_images.empty() && !masks_scanned_)
      Warn("no ground-truth masks: mask IoU is null");
    if (run_.label_images.empty() && opt_.mask_iou) Warn("labels/*.png missing: mask IoU is null");
    std::map<int, double> iou_of_class;
    for (int c = 0; c < classes_.K(); ++c) {
      const int m = class_map_[static_cast<size_t>(c)];
      iou_of_class[c] =
          MeanIou(c, m, c == 0 ? "static" : classes_.names[static_cast<size_t>(c)], &iou_csv);
      if (std::isfinite(iou_of_class[c])) res_.scorable = true;
    }
    map_iou_.clear();
    for (int c = 0; c < classes_.K(); ++c) {
      if (class_map_[static_cast<size_t>(c)] >= 0)
        map_iou_[class_map_[static_cast<size_t>(c)]] = iou_of_class[c];
    }
    // Per instance: frame -> (error, bestfit error) of the pose track attributed to it.
    for (int c = 1; c < classes_.K(); ++c) {
      const std::vector<int>& inst = classes_.instances_of_class[static_cast<size_t>(c)];
      const int m = class_map_[static_cast<size_t>(c)];
      std::map<int, std::map<int, Rigid3>>
          attributed;  // instance -> frame -> predicted camera_from_object
      std::map<int, Rigid3> run_poses;
      if (m >= 0) run_poses = CameraFromMap(run_, m, seq_, tol_);
      if (m >= 0 && run_poses.empty())
        Warn("object map " + std::to_string(m) + " has no trajectory: its pose errors are null");
      std::optional<Rigid3> map_from_object;
      for (const auto& [f, cfm] : run_poses) {
        const std::vector<std::pair<int, Rigid3>> cands = Candidates(inst, f);
        if (cands.empty()) continue;
        if (!map_from_object) {
          // The offset is fixed where the map starts, on the instance it was started on.
          const int id0 = InstanceAtStart(m, f, cands);
          for (const auto& [id, g] : cands) {
            if (id == id0) map_from_object = cfm.Inverse() * g;
          }
        }
        attributed[Nearest(cands, cfm * *map_from_object)][f] = cfm;
      }
      // Poses from before the map's detection (objects_history/), scored apart with the same
      // offset; frames with an online pose keep it.
      std::map<int, std::map<int, Rigid3>> history;
      auto h = run_.object_histories.find(m);
      if (m >= 0 && map_from_object && h != run_.object_histories.end()) {
        for (const auto& [f, cfm] : PosesByFrame(h->second, seq_, tol_, nullptr)) {
          if (run_poses.count(f)) continue;
          const std::vector<std::pair<int, Rigid3>> cands = Candidates(inst, f);
          if (!cands.empty()) history[Nearest(cands, cfm * *map_from_object)][f] = cfm;
        }
      }
      for (int id : inst) {
        Json o = OneObject(id, c, m, map_from_object.value_or(Rigid3()), attributed[id],
                           iou_of_class[c], &pose_csv);
        if (h != run_.object_histories.end() && map_from_object) {
          AddHistoryMetrics(id, *map_from_object, attributed[id], history[id], &o);
        }
        out.push_back(std::move(o));
      }
    }
    res_.side_files["objects.csv"] = pose_csv.str();
    if (!contingency_.empty()) res_.side_files["iou.csv"] = iou_csv.str();
    return out;
  }
  // (instance, ground-truth camera_from_object) of the instances in `inst` with a pose in frame f.
  std::vector<std::pair<int, Rigid3>> Candidates(const std::vector<int>& inst, int f) const {
    std::vector<std::pair<int, Rigid3>> cands;
    for (int id : inst) {
      const auto g = GtCameraFromObject(id, f);
      if (g) cands.emplace_back(id, *g);
    }
    return cands;
  }
  // Per frame of `track` (in order): translation (m) and rotation (deg) error of
  // camera_from_map * map_from_object against instance id's true camera_from_object.
  void TrackErrors(int id, const std::map<int, Rigid3>& track, const Rigid3& map_from_object,
                   std::vector<double>* te, std::vector<double>* re) const {
    for (const auto& [f, cfm] : track) {
      const Rigid3 g = *GtCameraFromObject(id, f);
      const Rigid3 p = cfm * map_from_object;
      te->push_back((p.translation - g.translation).norm());
      re->push_back(RotationAngle(p.Inverse() * g) * kRadToDeg);
    }
  }
  // (frames from `from` on in which instance id is visible, how many of them `track` has).
  std::pair<int, int> Coverage(int id, const std::map<int, Rigid3>& track, int from) const {
    int visible = 0, covered = 0;
    for (int f = std::max(from, 0); f < n_frames_; ++f) {
      if (Visible(f, id) <= 0) continue;
      ++visible;
      covered += track.count(f) ? 1 : 0;
    }
    return {visible, covered};
  }
  // The instance whose ground-truth pose is nearest to pred (cands not empty).
  static int Nearest(const std::vector<std::pair<int, Rigid3>>& cands, const Rigid3& pred) {
    size_t best = 0;
    for (size_t i = 1; i < cands.size(); ++i) {
      if ((cands[i].second.translation - pred.translation).norm() <
          (cands[best].second.translation - pred.translation).norm()) {
        best = i;
      }
    }
    return cands[best].first;
  }

  // Metrics of the online track together with the poses from before the detection: coverage,
  // translation and rotation RMSE under the online track's offset.
  void AddHistoryMetrics(int id, const Rigid3& map_from_object, const std::map<int, Rigid3>& track,
                         const std::map<int, Rigid3>& history, Json* o) const {
    std::map<int, Rigid3> all = history;
    for (const auto& [f, p] : track) all[f] = p;
    std::vector<double> te, re;
    TrackErrors(id, all, map_from_object, &te, &re);
    (*o)["frames_with_history"] = all.size();
    (*o)["ate_rmse_with_history_m"] = te.empty() ? Json(nullptr) : Json(Rms(te));
    (*o)["rot_rmse_with_history_deg"] = re.empty() ? Json(nullptr) : Json(Rms(re));
    if (masks_scanned_) {
      const auto [visible, covered] = Coverage(id, all, 0);
      if (visible > 0) (*o)["coverage_with_history"] = static_cast<double>(covered) / visible;
    }
  }

  std::optional<Rigid3> GtCameraFromObject(int id, int f) const {
    auto it = gt_.world_from_object.find(id);
    if (it == gt_.world_from_object.end() || f >= static_cast<int>(it->second.size()))
      return std::nullopt;
    const auto& wfo = it->second[static_cast<size_t>(f)];
    const auto& wfc = gt_.world_from_camera[static_cast<size_t>(f)];
    if (!wfo || !wfc) return std::nullopt;
    return wfc->Inverse() *
           *wfo;  // camera_from_object = inverse(world_from_camera) * world_from_object
  }

  // The instance a map was started on: most of the map's labelled points in that frame, else the
  // instance with the most visible pixels, else the first.
  int InstanceAtStart(int m, int f, const std::vector<std::pair<int, Rigid3>>& cands) const {
    std::map<int, int> votes;
    if (run_.labels && masks_scanned_) {
      for (size_t i = label_frame_begin_[static_cast<size_t>(f)];
           i < label_frame_begin_[static_cast<size_t>(f) + 1]; ++i) {
        if ((*run_.labels)[i].map == m && label_gt_[i] > 0) ++votes[label_gt_[i]];
      }
    }
    int best = cands.front().first, best_votes = -1, best_px = -1;
    for (const auto& [id, _] : cands) {
      const int v = votes.count(id) ? votes.at(id) : 0, px = Visible(f, id);
      if (v > best_votes || (v == best_votes && px > best_px)) {
        best = id;
        best_votes = v;
        best_px = px;
      }
    }
    return best;
  }

  Json OneObject(int id, int c, int m, const Rigid3& map_from_object,
                 const std::map<int, Rigid3>& track, double iou, std::ostringstream* csv) {
    Json o = {{"gt_id", id},
              {"name", ""},
              {"model", classes_.names[static_cast<size_t>(c)]},
              {"map_id", m >= 0 ? Json(m) : Json(nullptr)},
              {"ate_rmse_m", nullptr},
              {"rot_rmse_deg", nullptr},
              {"ate_rmse_bestfit_m", nullptr},
              {"rot_rmse_bestfit_deg", nullptr},
              {"coverage", nullptr},
              {"coverage_after_onset", nullptr},
              {"detection_latency_frames", nullptr},
              {"onset_frame", nullptr},
              {"iou_mean", NumberOrNull(iou)},
              {"f1", NumberOrNull(class_f1_[static_cast<size_t>(c)])}};
    for (const auto& info : seq_.info().objects) {
      if (info.id == id) o["name"] = info.name;
    }
    if (onset_.count(id)) o["onset_frame"] = onset_.at(id);
    // Best-fit offset map_from_object: translation is the mean of R_run^T (t_gt - t_run), rotation
    // the chordal mean of R_run^T R_gt (the two decouple because the error is measured at the
    // object origin).
    Eigen::Vector3d y_t = Eigen::Vector3d::Zero();
    Eigen::Matrix3d y_r = Eigen::Matrix3d::Zero();
    for (const auto& [f, cfm] : track) {
      const Rigid3 g = *GtCameraFromObject(id, f);
      y_t += cfm.R().transpose() * (g.translation - cfm.translation);
      y_r += cfm.R().transpose() * g.R();
    }
    std::vector<double> te, re, tb, rb;
    if (!track.empty()) {
      const Rigid3 best_fit(ProjectToRotation(y_r), y_t / static_cast<double>(track.size()));
      TrackErrors(id, track, map_from_object, &te, &re);
      TrackErrors(id, track, best_fit, &tb, &rb);
      size_t i = 0;
      for (const auto& [f, cfm] : track) {
        *csv << id << "," << m << "," << f << "," << Fmt(te[i], 9) << "," << Fmt(re[i], 6) << ","
             << Fmt(tb[i], 9) << "," << Fmt(rb[i], 6) << "\n";
        ++i;
      }
      o["ate_rmse_m"] = Rms(te);
      o["rot_rmse_deg"] = Rms(re);
      o["ate_rmse_bestfit_m"] = Rms(tb);
      o["rot_rmse_bestfit_deg"] = Rms(rb);
      o["frames_localised"] = track.size();
      res_.scorable = true;
    }
    if (masks_scanned_) {
      // coverage_after_onset leaves out the frames before the object first moved, in which no
      // method that finds objects by their motion can know it yet.
      const int onset = onset_.count(id) ? onset_.at(id) : -1;
      const auto [visible, covered] = Coverage(id, track, 0);
      const auto [visible_moved, covered_moved] =
          onset >= 0 ? Coverage(id, track, onset) : std::pair<int, int>{0, 0};
      o["visible_frames"] = visible;
      if (visible > 0) o["coverage"] = static_cast<double>(covered) / visible;
      if (visible_moved > 0) {
        o["coverage_after_onset"] = static_cast<double>(covered_moved) / visible_moved;
      }
      if (m >= 0 && onset_.count(id)) {
        const int first = MapFirstFrame(m);
        if (first >= 0) o["detection_latency_frames"] = first - onset_.at(id);
      }
    } else {
      Warn("no ground-truth masks: object coverage and detection latency are null");
    }
    return o;
  }

  // First frame in which the run shows map m: its first pose, labelled point or map_stats row.
  int MapFirstFrame(int m) const {
    int first = std::numeric_limits<int>::max();
    const auto poses = CameraFromMap(run_, m, seq_, tol_);
    if (!poses.empty()) first = poses.begin()->first;
    if (run_.labels) {
      for (const auto& l : *run_.labels) {
        if (l.map == m) {
          first = std::min(first, l.frame);
          break;
        }
      }
    }
    if (run_.map_stats) {
      for (const auto& r : *run_.map_stats) {
        if (r.map == m) first = std::min(first, r.frame);
      }
    }
    return first == std::numeric_limits<int>::max() ? -1 : first;
  }

  Json MapMetrics() {
    Json out = Json::array();
    std::map<int, std::pair<long long, long long>> contam;  // map -> (disagreeing, scored)
    if (run_.landmarks && masks_scanned_) {
      for (size_t i = 0; i < run_.landmarks->size(); ++i) {
        if (landmark_gt_[i] == kGtUnknown || landmark_boundary_[i]) continue;
        const int m = (*run_.landmarks)[i].map;
        auto it = map_class_.find(m);
        if (it == map_class_.end()) continue;
        auto& [bad, n] = contam[m];
        ++n;
        bad += classes_.Of(landmark_gt_[i]) != it->second;
      }
    } else {
      Warn(run_.landmarks ? "no ground-truth masks: map contamination is null"
                          : "landmarks.csv missing: map contamination is null");
    }
    for (int m : map_ids_) {
      Json j = {{"map_id", m},
                {"gt_id", nullptr},
                {"model", nullptr},
                {"keyframes", nullptr},
                {"point_landmarks", nullptr},
                {"plane_landmarks", nullptr},
                {"contamination", nullptr},
                {"iou_mean", nullptr}};
      auto it = map_class_.find(m);
      if (it != map_class_.end()) {
        const int c = it->second;
        j["model"] = classes_.names[static_cast<size_t>(c)];
        j["gt_id"] = c == 0 ? 0 : classes_.instances_of_class[static_cast<size_t>(c)].front();
        if (c > 0) j["gt_ids"] = classes_.instances_of_class[static_cast<size_t>(c)];
        if (map_iou_.count(m)) j["iou_mean"] = NumberOrNull(map_iou_.at(m));
      }
      if (run_.map_stats) {
        for (const auto& r : *run_.map_stats) {
          if (r.map != m) continue;  // the last row of the map holds its final size
          j["keyframes"] = r.keyframes;
          j["point_landmarks"] = r.point_landmarks;
          j["plane_landmarks"] = r.plane_landmarks;
        }
      }
      if (contam.count(m) && contam.at(m).second > 0) {
        j["contamination"] =
            static_cast<double>(contam.at(m).first) / static_cast<double>(contam.at(m).second);
        j["landmarks_scored"] = contam.at(m).second;
      }
      out.push_back(j);
    }
    if (!run_.map_stats) Warn("map_stats.csv missing: map sizes are null");
    return out;
  }

  Json RuntimeMetrics() {
    Json r = {
        {"frames", nullptr},           {"fps", nullptr},         {"ms_per_frame_median", nullptr},
        {"ms_per_frame_p95", nullptr}, {"peak_rss_mb", nullptr}, {"stages", nullptr}};
    // From runtime.json when recorded: peak memory, and the host probe of the run (how fast the
    // host was around it: compare scales run times by it, docs/batch.md).
    for (const char* key :
         {"peak_rss_mb", "host_probe_ms", "host_probe_version", "cpu_steal_pct"}) {
      if (run_.runtime && run_.runtime->contains(key) && (*run_.runtime)[key].is_number()) {
        r[key] = (*run_.runtime)[key];
      }
    }
    if (!run_.timings || run_.timings->total_ms.empty()) {
      Warn("timings.csv missing or empty: runtime metrics are null");
      return r;
    }
    const Timings& t = *run_.timings;
    double sum = 0.0;
    for (double v : t.total_ms) sum += v;
    r["frames"] = t.total_ms.size();
    r["fps"] =
        sum > 0 ? Json(static_cast<double>(t.total_ms.size()) / (sum / 1000.0)) : Json(nullptr);
    r["ms_per_frame_median"] = Percentile(t.total_ms, 50);
    r["ms_per_frame_p95"] = Percentile(t.total_ms, 95);
    r["ms_per_frame_max"] = Percentile(t.total_ms, 100);
    Json stages = Json::object();
    for (size_t s = 0; s < t.stages.size(); ++s) {
      stages[t.stages[s]] = {{"median_ms", Percentile(t.stage_ms[s], 50)},
                             {"p95_ms", Percentile(t.stage_ms[s], 95)},
                             {"max_ms", Percentile(t.stage_ms[s], 100)}};
    }
    r["stages"] = stages;
    return r;
  }

  Json AssignmentJson() const {
    Json pairs = Json::array();
    for (const auto& [m, c] : map_class_)
      pairs.push_back({{"map_id", m}, {"class", classes_.names[static_cast<size_t>(c)]}});
    Json ov = Json::array();
    for (size_t r = 0; r < overlap_.size(); ++r)
      ov.push_back({{"map_id", map_ids_[r]}, {"overlap", overlap_[r]}});
    return {{"source", assignment_source_},
            {"classes", classes_.names},
            {"pairs", pairs},
            {"overlap", ov}};
  }

  const RunFolder& run_;
  const Sequence& seq_;
  const GroundTruth& gt_;
  const EvalOptions& opt_;
  EvalImageSource images_;
  Classes classes_;
  bool synthetic_ = false;
  double tol_ = 0.02;
  int n_frames_ = 0;
  EvalResult res_;

  std::vector<int> map_ids_;
  bool masks_scanned_ = false;
  int frames_with_mask_ = 0;
  std::set<int> has_mask_;
  std::vector<std::map<int, int>> visible_px_;  // [frame][instance] mask pixels
  std::vector<int> label_gt_;                   // per label: mask id at its pixel (kGtUnknown)
  std::vector<uint8_t> label_boundary_;
  std::vector<size_t> label_frame_begin_;  // labels of frame f: [begin[f], begin[f+1])
  std::vector<int> landmark_gt_;
  std::vector<uint8_t> landmark_boundary_;
  std::map<int, Contingency> contingency_;  // frame -> pixel co-occurrence
  std::map<int, int> map_class_;            // map id -> class
  std::vector<int> class_map_;              // class -> map id or -1
  std::vector<std::vector<double>> overlap_;
  std::string assignment_source_ = "none";
  std::map<int, int> onset_;  // instance -> onset frame
  std::vector<double> class_f1_;
  std::map<int, double> map_iou_;
};

}  // namespace

void EvalOptions::Check() const {
  JR_CHECK(max_dt_s > 0 && max_dt_s <= 1.0, "EvalOptions.max_dt_s: must be in (0, 1] s, got ",
           max_dt_s);
  JR_CHECK(synthetic_dt_s > 0 && synthetic_dt_s <= max_dt_s,
           "EvalOptions.synthetic_dt_s: must be in (0, max_dt_s], got ", synthetic_dt_s);
  JR_CHECK(rpe_delta_frames >= 0, "EvalOptions.rpe_delta_frames: must be >= 0, got ",
           rpe_delta_frames);
  JR_CHECK(rpe_delta_s > 0, "EvalOptions.rpe_delta_s: must be > 0, got ", rpe_delta_s);
  JR_CHECK(boundary_radius_px >= 0 && boundary_radius_px <= 50,
           "EvalOptions.boundary_radius_px: must be in [0, 50], got ", boundary_radius_px);
  JR_CHECK(min_visible_pixels >= 1, "EvalOptions.min_visible_pixels: must be >= 1, got ",
           min_visible_pixels);
  JR_CHECK(min_motion_m >= 0 && motion_sigma_factor >= 0 && min_rotation_deg >= 0,
           "EvalOptions.min_motion_m, motion_sigma_factor, min_rotation_deg: must be >= 0");
}

EvalResult Evaluate(const RunFolder& run, const Sequence& seq, const GroundTruth& gt,
                    const EvalOptions& options, const EvalImageSource& images) {
  options.Check();
  return Evaluator(run, seq, gt, options, images).Run();
}

void WriteEvalResult(const EvalResult& result, const fs::path& metrics_path) {
  if (!metrics_path.parent_path().empty()) fs::create_directories(metrics_path.parent_path());
  Json m = result.metrics;
  Json files = Json::object();
  const std::string stem = metrics_path.stem().string();
  for (const auto& [suffix, text] : result.side_files) {
    const fs::path p = metrics_path.parent_path() / (stem + "." + suffix);
    WriteFileAtomic(p, text);
    files[suffix] = p.filename().string();
  }
  m["side_files"] = files;
  WriteFileAtomic(metrics_path, DumpJson(m));
}

std::string FormatSummaryTable(const Json& m) {
  auto num = [](const Json& j, const char* key, int prec) -> std::string {
    if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return "-";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", prec, j[key].get<double>());
    return buf;
  };
  std::ostringstream os;
  const Json& c = m["camera"];
  os << "camera   ATE rmse " << num(c, "ate_rmse_m", 4) << " m  mean " << num(c, "ate_mean_m", 4)
     << "  median " << num(c, "ate_median_m", 4) << "  max " << num(c, "ate_max_m", 4) << "  ("
     << (c["alignment"].is_object() ? c["alignment"]["mode"].get<std::string>() : "-") << ")\n";
  os << "         RPE " << num(c, "rpe_trans_rmse_m", 4) << " m " << num(c, "rpe_rot_rmse_deg", 3)
     << " deg  over " << num(c, "rpe_delta_frames", 0) << " frames "
     << num(c, "rpe_delta_trans_rmse_m", 4) << " m " << num(c, "rpe_delta_rot_rmse_deg", 3)
     << " deg\n";
  os << "         coverage " << num(c, "coverage", 3) << "  lost " << num(c, "lost_frames", 0)
     << "  keyframe ATE " << num(c, "keyframes_ate_rmse_m", 4) << " m\n";
  const Json& k = m["classification"];
  os << "classify n " << num(k, "n_points", 0) << "  acc " << num(k, "accuracy", 4) << "  P "
     << num(k, "object_precision", 4) << "  R " << num(k, "object_recall", 4) << "  F1 "
     << num(k, "object_f1", 4) << "  MCC " << num(k, "mcc", 4) << "\n";
  for (const auto& o : m["objects"]) {
    os << "object   " << o["gt_id"].get<int>() << " (" << o["model"].get<std::string>() << ") map "
       << (o["map_id"].is_number() ? std::to_string(o["map_id"].get<int>()) : "-") << "  ATE "
       << num(o, "ate_rmse_m", 4) << " m  rot " << num(o, "rot_rmse_deg", 3) << " deg  best-fit "
       << num(o, "ate_rmse_bestfit_m", 4) << " m  cov " << num(o, "coverage", 3) << " (after onset "
       << num(o, "coverage_after_onset", 3) << ")  latency "
       << num(o, "detection_latency_frames", 0) << "  IoU " << num(o, "iou_mean", 4) << "  F1 "
       << num(o, "f1", 4) << "\n";
  }
  for (const auto& mp : m["maps"]) {
    os << "map      " << mp["map_id"].get<int>() << " -> "
       << (mp["model"].is_string() ? mp["model"].get<std::string>() : "-") << "  keyframes "
       << num(mp, "keyframes", 0) << "  points " << num(mp, "point_landmarks", 0) << "  planes "
       << num(mp, "plane_landmarks", 0) << "  contamination " << num(mp, "contamination", 4)
       << "\n";
  }
  const Json& r = m["runtime"];
  os << "runtime  frames " << num(r, "frames", 0) << "  fps " << num(r, "fps", 2)
     << "  ms/frame median " << num(r, "ms_per_frame_median", 1) << "  p95 "
     << num(r, "ms_per_frame_p95", 1) << "  peak " << num(r, "peak_rss_mb", 0) << " MB\n";
  return os.str();
}

}  // namespace jr::eval
