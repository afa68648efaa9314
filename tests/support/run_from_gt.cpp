#include "support/run_from_gt.h"

#include <cstdio>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/fs.h"
#include "io/groundtruth.h"
#include "io/json.h"
#include "io/sequence.h"
#include "io/tum.h"

namespace jr::test {
namespace fs = std::filesystem;

void MakeTestSequence(const fs::path& dir, const TestSequenceOptions& o) {
  JR_CHECK(o.frames >= 2, "MakeTestSequence: needs at least 2 frames");
  SequenceInfo info;
  info.intrinsics.width = o.width;
  info.intrinsics.height = o.height;
  info.intrinsics.fx = info.intrinsics.fy = 150.0;
  info.intrinsics.cx = (o.width - 1) / 2.0;
  info.intrinsics.cy = (o.height - 1) / 2.0;
  info.fps = o.fps;
  info.has_sequence_json = true;
  info.objects.push_back({1, "box_a", "box", o.moves_from_frame});
  if (o.second_instance) info.objects.push_back({2, "box_b", "box", o.frames});
  SequenceWriter w(dir, info);
  for (int i = 0; i < o.frames; ++i) {
    const int moved = std::max(0, i - o.moves_from_frame + 1);
    cv::Mat bgr(o.height, o.width, CV_8UC3, cv::Scalar(90, 90, 90));
    cv::Mat depth(o.height, o.width, CV_16UC1,
                  cv::Scalar(static_cast<int>(2.0 * info.depth_scale)));
    cv::Mat mask(o.height, o.width, CV_16UC1, cv::Scalar(0));
    const cv::Rect box(20 + 2 * moved, 30, 40, 40);
    bgr(box).setTo(cv::Scalar(30, 160, 220));
    depth(box).setTo(cv::Scalar(static_cast<int>(1.0 * info.depth_scale)));
    mask(box).setTo(cv::Scalar(1));
    std::map<int, Rigid3> objects;
    const Rigid3 world_from_camera(QuatFromRpyDeg(0, 2.0 * i, 0), Eigen::Vector3d(0.01 * i, 0, 0));
    objects[1] = Rigid3(QuatFromRpyDeg(0, 0, 10), Eigen::Vector3d(-0.3 + o.step_m * moved, 0, 1.0));
    if (o.second_instance) {
      const cv::Rect box2(100, 30, 40, 40);
      mask(box2).setTo(cv::Scalar(2));
      depth(box2).setTo(cv::Scalar(static_cast<int>(1.2 * info.depth_scale)));
      objects[2] = Rigid3(QuatFromRpyDeg(0, 0, -20), Eigen::Vector3d(0.4, 0, 1.2));
    }
    w.AddFrame(o.t0 + i / o.fps, bgr, depth, mask, world_from_camera, objects);
  }
  w.Finish();
}

void WriteRunFromGroundTruth(const fs::path& seq_dir, const fs::path& run_dir,
                             const RunFromGtOptions& o) {
  const Sequence seq = Sequence::Open(seq_dir);
  const GroundTruth gt = LoadGroundTruth(seq);
  const Intrinsics& k = seq.info().intrinsics;
  fs::create_directories(run_dir / "keyframes");
  fs::create_directories(run_dir / "objects");
  if (o.write_label_images) fs::create_directories(run_dir / "labels");

  // One map per model, numbered from 1; each instance's onset from sequence.json.
  std::map<std::string, int> map_of_model;
  std::map<int, int> map_of_instance, onset_of_instance;
  for (const auto& obj : seq.info().objects) {
    const std::string model = obj.model.empty() ? obj.name : obj.model;
    if (!map_of_model.count(model)) {
      const int next = static_cast<int>(map_of_model.size()) + 1;
      map_of_model[model] = next;
    }
    map_of_instance[obj.id] = map_of_model[model];
    onset_of_instance[obj.id] = o.object_map_from_onset ? obj.moves_from_frame : 0;
  }
  auto map_at = [&](int mask_id, int frame) {
    if (mask_id == 0 || !map_of_instance.count(mask_id)) return 0;
    return frame >= onset_of_instance[mask_id] ? map_of_instance[mask_id] : 0;
  };

  Json config = {{"seed", 0},
                 {"git_commit", "test"},
                 {"sequence", {{"path", seq_dir.string()}, {"checksum", seq.Checksum()}}}};
  WriteFileAtomic(run_dir / "config.json", DumpJson(config));

  std::ostringstream frames, labels, stats, timings, landmarks;
  frames << "frame,timestamp,status,reason\n";
  labels << "frame,timestamp,kind,u,v,depth_m,segment,map\n";
  stats << "frame,map,keyframes,point_landmarks,plane_landmarks\n";
  timings << "frame,frontend,registration,mapping,total\n";
  landmarks << "map,landmark,kind,first_frame,u,v\n";
  std::vector<StampedPose> camera;
  std::map<int, std::vector<StampedPose>> keyframes, objects;
  std::map<int, int> landmark_count;
  std::map<int, int> map_keyframes;
  long long next_landmark = 0;
  std::map<std::pair<int, int>, bool> seen_landmark;  // (map, grid cell) already created
  for (int f = 0; f < seq.NumFrames(); ++f) {
    const double t = seq.frame(f).timestamp;
    const std::string ts = FormatTimestamp(t);
    const auto& wfc = gt.world_from_camera[static_cast<size_t>(f)];
    frames << f << "," << ts << "," << (wfc ? "ok" : "lost") << ","
           << (wfc ? "" : "no ground truth") << "\n";
    if (!wfc) continue;
    camera.push_back({t, *wfc});
    const bool key = f % o.keyframe_every == 0;
    if (key) {
      keyframes[0].push_back({t, *wfc});
      ++map_keyframes[0];
    }
    for (const auto& [id, poses] : gt.world_from_object) {
      const auto& wfo = poses[static_cast<size_t>(f)];
      if (!wfo || f < onset_of_instance[id]) continue;
      const int m = map_of_instance[id];
      // With several instances per model the map follows the first one (it was started on it).
      if (!objects[m].empty() && objects[m].back().timestamp == t) continue;
      const Rigid3 camera_from_object = wfc->Inverse() * *wfo;
      objects[m].push_back({t, camera_from_object});
      if (key) {
        keyframes[m].push_back({t, camera_from_object.Inverse()});
        ++map_keyframes[m];
      }
    }
    if (gt.mask_paths[static_cast<size_t>(f)].empty()) continue;
    const cv::Mat mask = gt.LoadMask(f, k);
    const RgbdFrame rgbd = seq.Load(f);
    for (int v = o.grid_step_px / 2; v < k.height; v += o.grid_step_px) {
      for (int u = o.grid_step_px / 2; u < k.width; u += o.grid_step_px) {
        const int id = mask.at<uint16_t>(v, u);
        const int m = map_at(id, f);
        const float z = rgbd.depth.at<float>(v, u);
        labels << f << "," << ts << "," << (z > 0 ? "point3d" : "point2d") << "," << u << "," << v
               << "," << z << ",-1," << m << "\n";
        // A landmark per grid cell and map, created the first time the map sees that cell with
        // the right label, so no landmark is contaminated.
        const bool right_map = m == (id == 0 ? 0 : map_of_instance[id]);
        if (o.write_landmarks && right_map && !seen_landmark[{m, v * k.width + u}]) {
          seen_landmark[{m, v * k.width + u}] = true;
          landmarks << m << "," << next_landmark++ << ",point," << f << "," << u << "," << v
                    << "\n";
          ++landmark_count[m];
        }
      }
    }
    if (o.write_label_images) {
      cv::Mat lab(mask.size(), CV_16UC1);
      for (int v = 0; v < mask.rows; ++v) {
        for (int u = 0; u < mask.cols; ++u)
          lab.at<uint16_t>(v, u) = static_cast<uint16_t>(map_at(mask.at<uint16_t>(v, u), f));
      }
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", f);
      JR_CHECK(cv::imwrite((run_dir / "labels" / name).string(), lab), "cannot write label image");
    }
    for (const auto& [m, n] : landmark_count) {
      stats << f << "," << m << "," << map_keyframes[m] << "," << n << ",0\n";
    }
    timings << f << ",10.5,20.25,5," << 10.5 + 20.25 + 5 + (f % 3) << "\n";
  }
  WriteFileAtomic(run_dir / "frames.csv", frames.str());
  WriteFileAtomic(run_dir / "camera.txt",
                  FormatTumTrajectory(camera, "world_from_camera (from ground truth)"));
  for (const auto& [m, kf] : keyframes) {
    WriteFileAtomic(run_dir / "keyframes" / (std::to_string(m) + ".txt"),
                    FormatTumTrajectory(kf, "map_from_camera"));
  }
  for (const auto& [m, traj] : objects) {
    WriteFileAtomic(run_dir / "objects" / (std::to_string(m) + ".txt"),
                    FormatTumTrajectory(traj, "camera_from_objectmap"));
  }
  WriteFileAtomic(run_dir / "labels.csv", labels.str());
  WriteFileAtomic(run_dir / "map_stats.csv", stats.str());
  WriteFileAtomic(run_dir / "timings.csv", timings.str());
  if (o.write_landmarks) WriteFileAtomic(run_dir / "landmarks.csv", landmarks.str());
}

}  // namespace jr::test
