// Map clouds fused from keyframes, their OSMesa renderings and the object model quality.
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/error.h"
#include "eval/model_quality.h"
#include "eval/report/common.h"
#include "eval/report/context.h"
#include "eval/trajectory.h"
#include "io/ply.h"
#include "render/point_render.h"

namespace jr::report {

namespace fs = std::filesystem;

int RunContext::FrameOf(double t) const {
  const auto it = frame_of_stamp_ms.find(static_cast<int>(std::lround(t * 1e4)));
  if (it != frame_of_stamp_ms.end()) return it->second;
  if (!seq) return -1;
  // Recorded sequences: nearest frame within 0.02 s.
  const auto& fr = seq->frames();
  const auto lb = std::lower_bound(fr.begin(), fr.end(), t,
                                   [](const FrameEntry& e, double x) { return e.timestamp < x; });
  int best = -1;
  double best_dt = 0.02;
  for (auto it2 = lb == fr.begin() ? lb : lb - 1; it2 != fr.end() && it2 <= lb; ++it2) {
    if (std::abs(it2->timestamp - t) <= best_dt) {
      best_dt = std::abs(it2->timestamp - t);
      best = it2->index;
    }
  }
  return best;
}

std::map<int, Rigid3> RunContext::CameraPoses() const {
  std::map<int, Rigid3> out;
  if (!run.camera) return out;
  for (const auto& p : *run.camera) {
    const int f = FrameOf(p.timestamp);
    if (f >= 0) out[f] = p.pose;
  }
  return out;
}

std::map<int, Rigid3> RunContext::ObjectPoses(int map) const {
  std::map<int, Rigid3> out;
  const auto it = run.objects.find(map);
  if (it == run.objects.end()) return out;
  for (const auto& p : it->second) {
    const int f = FrameOf(p.timestamp);
    if (f >= 0) out[f] = p.pose;
  }
  return out;
}

std::optional<Rigid3> RunContext::InitialWorldFromMap(int map) const {
  if (map == 0) return Rigid3();
  const auto cams = CameraPoses();
  for (const auto& [f, camera_from_objectmap] : ObjectPoses(map)) {
    const auto c = cams.find(f);
    if (c != cams.end()) return c->second * camera_from_objectmap;
  }
  return std::nullopt;
}

std::optional<std::pair<int, std::string>> RunContext::InstanceOfMap(int map) const {
  if (!metrics.is_object() || !metrics.contains("objects")) return std::nullopt;
  for (const auto& o : metrics["objects"]) {
    if (o.value("map_id", Json()).is_number_integer() && o["map_id"].get<int>() == map &&
        o.value("gt_id", Json()).is_number_integer()) {
      return std::make_pair(o["gt_id"].get<int>(), o.value("model", std::string()));
    }
  }
  return std::nullopt;
}

std::optional<Rigid3> RunContext::MapFromObject(int map, int instance) const {
  if (!gt) return std::nullopt;
  const auto it = gt->world_from_object.find(instance);
  if (it == gt->world_from_object.end()) return std::nullopt;
  for (const auto& [f, camera_from_objectmap] : ObjectPoses(map)) {
    const size_t fi = static_cast<size_t>(f);
    if (fi >= gt->world_from_camera.size() || !gt->world_from_camera[fi] ||
        fi >= it->second.size() || !it->second[fi])
      continue;
    const Rigid3 gt_camera_from_object = gt->world_from_camera[fi]->Inverse() * *it->second[fi];
    return camera_from_objectmap.Inverse() * gt_camera_from_object;
  }
  return std::nullopt;
}

namespace {

MapCloud FromPly(const fs::path& p, int map, const std::string& what) {
  const Mesh m = ReadPly(p);
  MapCloud c;
  c.p_in_map = m.vertices;
  if (m.colors.size() == m.vertices.size()) {
    c.rgb = m.colors;
  } else {
    c.rgb.assign(m.vertices.size(), MapColor(map));
  }
  c.source =
      what + " (" + p.filename().string() + ", " + std::to_string(m.vertices.size()) + " points)";
  return c;
}

}  // namespace

void BuildClouds(RunContext& ctx) {
  const fs::path maps = ctx.run.dir / "maps";
  std::map<int, std::vector<int>> fuse_frames;  // map -> keyframe frames to fuse
  for (int m : ctx.MapIds()) {
    const fs::path dense = maps / (std::to_string(m) + "_dense.ply");
    try {
      if (fs::exists(dense)) {
        ctx.clouds[m] = FromPly(dense, m, "fused keyframe points");
        continue;
      }
    } catch (const Error& e) {
      ctx.warnings.push_back(e.what());
    }
    const auto kf = ctx.run.keyframes.find(m);
    const bool labels_ok = m == 0 || !ctx.run.label_images.empty();
    if (ctx.seq && kf != ctx.run.keyframes.end() && !kf->second.empty() && labels_ok) {
      std::vector<int> frames;
      for (const auto& p : kf->second) {
        const int f = ctx.FrameOf(p.timestamp);
        if (f >= 0) frames.push_back(f);
      }
      const size_t n = frames.size(), want = static_cast<size_t>(ctx.options.fuse_keyframes);
      std::vector<int> pick;
      for (size_t k = 0; k < std::min(n, want); ++k)
        pick.push_back(frames[(n <= want || want == 1) ? k : k * (n - 1) / (want - 1)]);
      if (!pick.empty()) {
        fuse_frames[m] = pick;
        continue;
      }
    }
    const fs::path sparse = maps / (std::to_string(m) + ".ply");
    try {
      if (fs::exists(sparse)) {
        ctx.clouds[m] = FromPly(sparse, m, "landmarks");
        continue;
      }
    } catch (const Error& e) {
      ctx.warnings.push_back(e.what());
    }
    ctx.missing.push_back("map " + std::to_string(m) + ": no points to draw (no maps/" +
                          std::to_string(m) + "_dense.ply or maps/" + std::to_string(m) +
                          ".ply, and no keyframes with sequence images and labels/*.png to fuse)");
  }
  if (fuse_frames.empty()) return;
  // Each frame is loaded once for all maps that use it as a keyframe.
  std::map<int, std::vector<int>> maps_of_frame;
  for (const auto& [m, frames] : fuse_frames)
    for (int f : frames) maps_of_frame[f].push_back(m);
  std::map<int, std::map<int, Rigid3>> map_from_camera;  // map -> frame -> pose
  for (const auto& [m, frames] : fuse_frames) {
    for (const auto& p : ctx.run.keyframes.at(m)) {
      const int f = ctx.FrameOf(p.timestamp);
      if (f >= 0) map_from_camera[m][f] = p.pose;
    }
  }
  const Intrinsics& K = ctx.seq->info().intrinsics;
  const int s = ctx.options.fuse_stride_px;
  for (const auto& [f, ms] : maps_of_frame) {
    RgbdFrame fr;
    cv::Mat labels;
    try {
      fr = ctx.seq->Load(f);
      const auto li = ctx.run.label_images.find(f);
      if (li != ctx.run.label_images.end()) {
        labels = cv::imread(li->second.string(), cv::IMREAD_UNCHANGED);
        if (labels.type() != CV_16UC1 || labels.size() != fr.depth.size()) labels.release();
      }
    } catch (const Error& e) {
      ctx.warnings.push_back(std::string("fusing keyframe ") + std::to_string(f) + ": " + e.what());
      continue;
    }
    for (int m : ms) {
      // Objects need the labels to know their pixels; the static map takes every pixel not
      // labelled as another map.
      if (m != 0 && labels.empty()) continue;
      const Rigid3& T = map_from_camera[m][f];
      const Eigen::Matrix3f R = T.R().cast<float>();
      const Eigen::Vector3f t = T.translation.cast<float>();
      MapCloud& c = ctx.clouds[m];
      for (int v = 0; v < fr.depth.rows; v += s) {
        for (int u = 0; u < fr.depth.cols; u += s) {
          const float z = fr.depth.at<float>(v, u);
          if (z <= 0) continue;
          if (!labels.empty()) {
            const int l = labels.at<uint16_t>(v, u);
            if (m == 0 ? (l != 0 && l != 65535) : l != m) continue;
          }
          const Eigen::Vector3f pc = K.Backproject(u, v, z).cast<float>();
          c.p_in_map.push_back(R * pc + t);
          const cv::Vec3b bgr = fr.rgb.at<cv::Vec3b>(v, u);
          c.rgb.push_back({bgr[2], bgr[1], bgr[0]});
        }
      }
    }
  }
  for (const auto& [m, frames] : fuse_frames) {
    MapCloud& c = ctx.clouds[m];
    c.source = "fused from " + std::to_string(frames.size()) +
               " keyframes with the sequence's depth (" + std::to_string(c.p_in_map.size()) +
               " points)";
    if (c.p_in_map.empty()) {
      ctx.missing.push_back("map " + std::to_string(m) + ": its keyframes hold no labelled pixels");
      ctx.clouds.erase(m);
    }
  }
}

void AddModelQuality(RunContext& ctx) {
  if (!ctx.gt || !ctx.metrics.is_object() || !ctx.metrics.contains("objects")) return;
  eval::ModelQualityOptions mo;
  for (auto& o : ctx.metrics["objects"]) {
    o["model_accuracy_m"] = nullptr;
    o["model_completeness"] = nullptr;
    if (!o.value("map_id", Json()).is_number_integer()) continue;
    const int m = o["map_id"].get<int>(), id = o.value("gt_id", 0);
    const std::string model = o.value("model", std::string());
    auto why_not = [&](const std::string& reason) {
      const std::string w = "object " + std::to_string(id) + ": model quality is null: " + reason;
      ctx.warnings.push_back(w);
      ctx.metrics["warnings"].push_back(w);
    };
    // The map's points are scored against the instance the map started on (its offset).
    const auto inst = ctx.InstanceOfMap(m);
    if (inst && inst->first != id) {
      why_not("map " + std::to_string(m) + " is scored on instance " + std::to_string(inst->first));
      continue;
    }
    const auto cloud = ctx.clouds.find(m);
    if (cloud == ctx.clouds.end()) {
      why_not("map " + std::to_string(m) + " has no points");
      continue;
    }
    const fs::path mesh_path = ctx.gt->ModelPath(model);
    if (!fs::exists(mesh_path)) {
      why_not(mesh_path.string() + " missing");
      continue;
    }
    const auto map_from_object = ctx.MapFromObject(m, id);
    if (!map_from_object) {
      why_not("no frame with both the map's pose and the ground truth");
      continue;
    }
    try {
      const Mesh mesh = ReadPly(mesh_path);
      const Rigid3 object_from_map = map_from_object->Inverse();
      std::vector<Eigen::Vector3f> pts;
      pts.reserve(cloud->second.p_in_map.size());
      for (const auto& p : cloud->second.p_in_map)
        pts.push_back((object_from_map * p.cast<double>()).cast<float>());
      const auto samples = eval::SampleMeshSurface(mesh, mo);
      const auto visible = eval::VisibleSamples(samples, *ctx.seq, *ctx.gt, id, mo);
      const eval::ModelQuality q = eval::ScoreModel(pts, mesh, samples, visible, mo);
      o["model_points"] = q.model_points;
      if (q.has_accuracy) o["model_accuracy_m"] = q.accuracy_m;
      if (!q.success) {
        why_not(q.reason);
        continue;
      }
      o["model_accuracy_m"] = q.accuracy_m;
      o["model_completeness"] = q.completeness;
      o["model_visible_samples"] = q.visible_samples;
    } catch (const Error& e) {
      why_not(e.what());
    }
  }
}

namespace {

Eigen::Vector3d Median3(std::vector<Eigen::Vector3f> pts) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  if (pts.empty()) return m;
  for (int k = 0; k < 3; ++k) {
    std::vector<float> v(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) v[i] = pts[i][k];
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    m[k] = v[v.size() / 2];
  }
  return m;
}

double Percentile90Radius(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3d& c) {
  if (pts.empty()) return 1.0;
  std::vector<double> d;
  const size_t stride = std::max<size_t>(1, pts.size() / 20000);
  for (size_t i = 0; i < pts.size(); i += stride) d.push_back((pts[i].cast<double>() - c).norm());
  const size_t k = d.size() * 9 / 10;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(k), d.end());
  return std::max(0.05, d[k]);
}

std::vector<Eigen::Vector3f> Transformed(const std::vector<Eigen::Vector3f>& p, const Rigid3& T) {
  std::vector<Eigen::Vector3f> o;
  o.reserve(p.size());
  const Eigen::Matrix3f R = T.R().cast<float>();
  const Eigen::Vector3f t = T.translation.cast<float>();
  for (const auto& x : p) o.push_back(R * x + t);
  return o;
}

std::string Figure(const std::string& img, const std::string& caption) {
  return "<figure><img src=\"" + HtmlEscape(img) + "\" alt=\"" + HtmlEscape(caption) +
         "\"><figcaption>" + HtmlEscape(caption) + "</figcaption></figure>\n";
}

}  // namespace

void RenderScene(RunContext& ctx, std::string* html, std::vector<std::string>* images) {
  *html += "<h2 id=\"maps\">Maps</h2>\n";
  if (ctx.clouds.empty()) {
    *html +=
        "<p class=\"missing\">No map could be drawn (see <a href=\"#missing\">missing</a>).</p>\n";
    return;
  }
  *html += "<ul>";
  for (const auto& [m, c] : ctx.clouds) {
    *html += "<li><span class=\"swatch\" style=\"background:" + MapColorHex(m) + "\"></span>map " +
             std::to_string(m) + (m == 0 ? " (static)" : "") + ": " + HtmlEscape(c.source) +
             "</li>";
  }
  *html += "</ul>\n";
  // Scene intrinsics: the sequence's camera scaled to the report width (same field of view).
  Intrinsics K;
  if (ctx.seq) {
    const Intrinsics& S = ctx.seq->info().intrinsics;
    const double s = static_cast<double>(ctx.options.view_width_px) / S.width;
    K.width = ctx.options.view_width_px;
    K.height = std::max(1, static_cast<int>(std::lround(S.height * s)));
    K.fx = S.fx * s;
    K.fy = S.fy * s;
    K.cx = (S.cx + 0.5) * s - 0.5;
    K.cy = (S.cy + 0.5) * s - 0.5;
  } else {
    K.width = ctx.options.view_width_px;
    K.height = ctx.options.view_width_px * 3 / 4;
    K.fx = K.fy = 0.8 * K.width;
    K.cx = (K.width - 1) / 2.0;
    K.cy = (K.height - 1) / 2.0;
  }
  // One OpenGL context at a time: the scene renderer is gone before the object renderer starts.
  std::map<int, std::string> in_scene_html;
  const std::array<uint8_t, 3> bg = {250, 250, 250};
  auto add_to = [&](std::string* h, const std::string& rel, const cv::Mat& img,
                    const std::string& caption) {
    images->push_back(WritePng(ctx.out, rel, img));
    *h += Figure(rel, caption);
  };
  Eigen::Vector3d up = -Eigen::Vector3d::UnitY(), forward = Eigen::Vector3d::UnitZ();
  {
    PointRenderer r(K);
    // Map placement: the static map is the world; each object map at its initial pose.
    std::map<int, Rigid3> world_from_map;
    std::vector<Eigen::Vector3f> all_world;
    for (const auto& [m, c] : ctx.clouds) {
      const auto T = ctx.InitialWorldFromMap(m);
      if (!T) {
        ctx.missing.push_back(
            "map " + std::to_string(m) +
            ": not placed in the scene (no frame with both its pose and camera.txt)");
        continue;
      }
      world_from_map[m] = *T;
      const size_t stride = std::max<size_t>(1, c.p_in_map.size() / 5000);
      for (size_t i = 0; i < c.p_in_map.size(); i += stride)
        all_world.push_back((*T * c.p_in_map[i].cast<double>()).cast<float>());
    }
    std::map<int, int> geo_rgb, geo_map;
    for (const auto& [m, T] : world_from_map) {
      const MapCloud& c = ctx.clouds.at(m);
      geo_rgb[m] = r.AddPoints(c.p_in_map, c.rgb);
      geo_map[m] = r.AddPoints(c.p_in_map, {MapColor(m)});
    }
    // Trajectories: the estimate in the world; the ground truth aligned onto it (se3 on positions).
    const auto cams = ctx.CameraPoses();
    Rigid3 first_camera;
    if (!cams.empty()) first_camera = cams.begin()->second;
    int geo_est = -1, geo_gt = -1;
    std::vector<Eigen::Vector3f> est_path;
    for (const auto& [f, T] : cams) est_path.push_back(T.translation.cast<float>());
    if (est_path.size() >= 2) geo_est = r.AddPolyline(est_path, {220, 30, 30});
    if (ctx.gt && cams.size() >= 2) {
      std::vector<Eigen::Vector3d> e, g;
      for (const auto& [f, T] : cams) {
        const size_t fi = static_cast<size_t>(f);
        if (fi < ctx.gt->world_from_camera.size() && ctx.gt->world_from_camera[fi]) {
          e.push_back(T.translation);
          g.push_back(ctx.gt->world_from_camera[fi]->translation);
        }
      }
      const auto al = eval::AlignPositions(e, g, false);
      if (al.success) {
        const Rigid3 run_from_gt = al.gt_from_est.Inverse();
        std::vector<Eigen::Vector3f> gp;
        for (const auto& p : ctx.gt->world_from_camera)
          if (p) gp.push_back((run_from_gt * p->translation).cast<float>());
        geo_gt = r.AddPolyline(gp, {30, 170, 60});
      }
    }
    up = -first_camera.R().col(1);
    forward = first_camera.R().col(2);
    const Eigen::Vector3d target = Median3(all_world);
    const double radius = Percentile90Radius(all_world, target);
    const Rigid3 overview = OrbitView(target, 2.6 * radius, 35.0, 35.0, up, forward);
    auto items = [&](const std::map<int, int>& geo, bool with_paths) {
      std::vector<PointDrawItem> it;
      for (const auto& [m, g] : geo) it.push_back({g, world_from_map[m], 2.f, 2.f});
      if (with_paths && geo_est >= 0) it.push_back({geo_est, Rigid3(), 1.f, 2.f});
      if (with_paths && geo_gt >= 0) it.push_back({geo_gt, Rigid3(), 1.f, 2.f});
      return it;
    };
    *html += "<div class=\"row\">\n";
    auto add = [&](const std::string& rel, const cv::Mat& img, const std::string& caption) {
      add_to(html, rel, img, caption);
    };
    add("img/scene_overview_rgb.png", r.Render(overview, items(geo_rgb, false), bg),
        "all maps, image colours, objects at their initial pose (overview)");
    add("img/scene_overview_maps.png", r.Render(overview, items(geo_map, true), bg),
        "maps by colour; camera trajectory: estimate red, ground truth green (overview)");
    add("img/scene_first_camera.png", r.Render(first_camera, items(geo_rgb, false), bg),
        "all maps from the first camera");
    add("img/scene_first_camera_maps.png", r.Render(first_camera, items(geo_map, false), bg),
        "maps by colour from the first camera");
    *html += "</div>\n";
    for (const auto& [m, T] : world_from_map) {
      if (m == 0 || !world_from_map.count(0)) continue;
      // Figure 4A right: the object model at its initial pose in the static map, tinted.
      std::vector<PointDrawItem> it = {{geo_rgb[0], Rigid3(), 2.f, 1.f}, {geo_map[m], T, 3.f, 1.f}};
      add_to(&in_scene_html[m], "img/object" + std::to_string(m) + "_in_scene.png",
             r.Render(first_camera, it, bg),
             "map " + std::to_string(m) + " (tinted) at its initial pose in the static map");
    }
  }

  // Each object model alone from 4 viewpoints, next to the ground-truth model.
  Intrinsics Ko;
  Ko.width = Ko.height = ctx.options.object_view_px;
  Ko.fx = Ko.fy = 1.2 * Ko.width;
  Ko.cx = Ko.cy = (Ko.width - 1) / 2.0;
  PointRenderer ro(Ko);
  const double half_fov = std::atan(0.5 * Ko.width / Ko.fx);
  for (const auto& [m, c] : ctx.clouds) {
    if (m == 0) continue;
    *html += "<h3>Object map " + std::to_string(m) + "</h3>\n";
    const auto inst = ctx.InstanceOfMap(m);
    std::optional<Rigid3> object_from_map;
    std::optional<Mesh> gt_mesh;
    std::string model;
    if (inst) {
      model = inst->second;
      const auto mfo = ctx.MapFromObject(m, inst->first);
      if (mfo) object_from_map = mfo->Inverse();
      if (ctx.gt && fs::exists(ctx.gt->ModelPath(model))) {
        try {
          gt_mesh = ReadPly(ctx.gt->ModelPath(model));
        } catch (const Error& e) {
          ctx.warnings.push_back(e.what());
        }
      }
    }
    if (ctx.gt && !gt_mesh)
      ctx.missing.push_back(
          "object map " + std::to_string(m) + ": no ground-truth model " +
          (model.empty() ? "(map not paired with an object)" : ctx.gt->ModelPath(model).string()));
    // Views in the object frame when the offset is known, else in the map's frame.
    const Rigid3 frame_from_map = object_from_map.value_or(Rigid3());
    const auto pts = Transformed(c.p_in_map, frame_from_map);
    Eigen::Vector3d centre = Median3(pts);
    double rad = Percentile90Radius(pts, centre);
    if (gt_mesh && object_from_map) {
      centre = 0.5 * (gt_mesh->BoundsMin() + gt_mesh->BoundsMax()).cast<double>();
      rad = 0.5 * (gt_mesh->BoundsMax() - gt_mesh->BoundsMin()).norm();
    }
    // World up and the first camera's view direction, expressed in the view frame.
    Eigen::Vector3d up_v = up, fwd_v = forward;
    const auto wfm = ctx.InitialWorldFromMap(m);
    if (wfm) {
      const Rigid3 frame_from_world = frame_from_map * wfm->Inverse();
      up_v = frame_from_world.rotation * up;
      fwd_v = frame_from_world.rotation * forward;
    }
    const int g_model = ro.AddPoints(pts, c.rgb);
    const int g_gt = gt_mesh && object_from_map ? ro.AddMesh(*gt_mesh, {180, 180, 180}) : -1;
    const double dist = rad / std::sin(half_fov) * 1.05;
    *html += "<div class=\"row\">\n";
    for (int k = 0; k < 4; ++k) {
      const Rigid3 view = OrbitView(centre, dist, 90.0 * k, 25.0, up_v, fwd_v);
      const std::string base = "img/object" + std::to_string(m) + "_view" + std::to_string(k);
      add_to(html, base + ".png", ro.Render(view, {{g_model, Rigid3(), 3.f, 1.f}}, bg),
             "map " + std::to_string(m) + " model, view " + std::to_string(k + 1));
      if (g_gt >= 0)
        add_to(html, base + "_gt.png", ro.Render(view, {{g_gt, Rigid3(), 1.f, 1.f}}, bg),
               "ground truth " + model + ", view " + std::to_string(k + 1));
    }
    *html += in_scene_html[m] + "</div>\n";
  }
}

}  // namespace jr::report
