#include "pipeline/run.h"

#include <sys/resource.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/host_probe.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/timer.h"
#include "geometry/mesh.h"
#include "io/image.h"
#include "io/ply.h"
#include "io/tum.h"
#include "pipeline/history.h"
#include "pipeline/pipeline.h"

namespace jr {

namespace {

double PeakRssMb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

std::string Num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string Ms(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", x);
  return buf;
}

}  // namespace

std::string RunSummary::Format() const {
  std::ostringstream s;
  s << "frames " << frames << " (ok " << ok << ", lost " << lost << ", skipped " << skipped
    << "), maps " << maps << ", " << Num(wall_time_s) << " s ("
    << Num(wall_time_s > 0 ? frames / wall_time_s : 0.0) << " fps), peak RSS " << Num(peak_rss_mb)
    << " MB\n";
  for (const std::string& e : events) s << "  " << e << "\n";
  return s.str();
}

RunSummary RunPipeline(const Sequence& seq, const RunOptions& ro) {
  Timer wall;
  const PipelineOptions& po = ro.pipeline;
  po.Check();
  const Intrinsics& cam = seq.info().intrinsics;

  Vocabulary vocab;
  const bool has_vocab = !po.vocabulary.empty();
  if (has_vocab) vocab = LoadVocabulary(po.vocabulary);
  cv::Mat init_mask;
  if (!po.init.object_mask.empty()) {
    init_mask = cv::imread(po.init.object_mask, cv::IMREAD_UNCHANGED);
    JR_CHECK(!init_mask.empty(), "init.object_mask: cannot read \"" + po.init.object_mask + "\"");
    JR_CHECK(
        init_mask.channels() == 1 && (init_mask.depth() == CV_8U || init_mask.depth() == CV_16U),
        "init.object_mask: \"" + po.init.object_mask + "\" must be an 8- or 16-bit grey PNG");
  }

  StagedDir staged(ro.out_dir, ro.overwrite);
  const fs::path dir = staged.path();
  fs::create_directories(dir / "labels");
  fs::create_directories(dir / "keyframes");
  fs::create_directories(dir / "objects");
  fs::create_directories(dir / "maps");

  Json config = ro.config;
  config["git_commit"] = ro.git_commit.empty() ? Json(nullptr) : Json(ro.git_commit);
  config["seed"] = ro.seed;
  config["sequence"] = {{"path", seq.dir().string()}, {"checksum", seq.Checksum()}};
  WriteFileAtomic(dir / "config.json", DumpJson(config));

  Pipeline pipe(po, cam, has_vocab ? &vocab : nullptr, ro.seed, init_mask);
  const int n = ro.max_frames > 0 ? std::min(ro.max_frames, seq.NumFrames()) : seq.NumFrames();
  std::ostringstream frames_csv, labels_csv, stats_csv, timings_csv;
  frames_csv << "frame,timestamp,status,reason\n";
  labels_csv << "frame,timestamp,kind,u,v,depth_m,segment,map\n";
  stats_csv << "frame,map,keyframes,point_landmarks,plane_landmarks\n";
  timings_csv << "frame";
  for (const std::string& s : Pipeline::StageNames()) timings_csv << "," << s;
  timings_csv << ",total\n";
  std::map<MapId, std::vector<StampedPose>> objects;
  std::map<int, StampedPose> camera_of_frame;  // frame -> world_from_camera, localised frames
  RunSummary sum;
  // How fast the host is around this run (core/host_probe.h): before and after the frames, so
  // that `jointrecon compare` can tell a slower pipeline from a slower host.
  const double probe_before_ms = HostProbeDefaultMs();
  const HostCpuTicks ticks_before = ReadHostCpuTicks();
  Progress progress("run", n, ro.progress);
  // Frame j's images; the load time goes to *ms when ms is not null (only for a load on this
  // thread: the prefetch worker's loader gets null).
  auto loader = [&seq](int j, double* ms) -> FrameLoader {
    return [&seq, j, ms] {
      Timer t_load;
      RgbdFrame rgbd = seq.Load(j);
      if (ms) *ms = t_load.ElapsedMs();
      return FrameImages{rgbd.rgb, rgbd.depth};
    };
  };
  for (int i = 0; i < n; ++i) {
    const double ts = seq.frame(i).timestamp;
    Timer t_frame;
    FrameOutput out;
    double load_ms = 0.0;
    try {
      // Frame i + 1 is loaded on the pipeline's prefetch worker during frame i (overlap_frontend);
      // then frame i + 1's own loader is not called and its load_ms stays 0.
      out = pipe.ProcessFrame(i, ts, loader(i, &load_ms), i + 1,
                              i + 1 < n ? loader(i + 1, nullptr) : FrameLoader());
    } catch (const Error& e) {
      // An unreadable frame or one of the wrong size: recorded, the run goes on.
      LogWarn("frame ", i, ": ", e.what());
      out = pipe.SkipFrame(i, ts, std::string("unreadable input: ") + e.what());
    }
    const std::string tss = FormatTimestamp(ts);
    std::string reason = out.reason;
    for (char& c : reason) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    frames_csv << i << "," << tss << "," << out.status << "," << reason << "\n";
    sum.ok += out.status == "ok";
    sum.lost += out.status == "lost";
    sum.skipped += out.status == "skipped";
    if (out.world_from_camera) {
      camera_of_frame[i] = {ts, *out.world_from_camera};
    }
    for (const auto& [m, pose] : out.camera_from_objectmap) objects[m].push_back({ts, pose});
    for (const LabelRow& l : out.labels) {
      labels_csv << i << "," << tss << "," << (l.has_depth ? "point3d" : "point2d") << ","
                 << Num(l.u) << "," << Num(l.v) << "," << Num(l.depth_m) << "," << l.segment << ","
                 << l.map << "\n";
    }
    if (!out.label_image.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", i);
      WriteImage(dir / "labels" / name, out.label_image);
    }
    for (const auto& [m, s] : out.stats) {
      stats_csv << i << "," << m << "," << s.keyframes << "," << s.point_landmarks << ","
                << s.plane_landmarks << "\n";
    }
    timings_csv << i;
    for (const auto& [name, t] : out.timings_ms) timings_csv << "," << Ms(t);
    timings_csv << "," << Ms(t_frame.ElapsedMs() - load_ms) << "\n";
    for (const std::string& e : out.events) {
      sum.events.push_back(e);
      if (ro.progress) LogInfo(e);
    }
    progress.Update(i + 1);
  }
  progress.Finish();
  for (const std::string& e : pipe.Finish()) {
    if (ro.progress) LogInfo(e);
  }
  const double steal_pct = StealPercent(ticks_before, ReadHostCpuTicks());
  const double probe_after_ms = HostProbeDefaultMs();

  WriteFileAtomic(dir / "frames.csv", frames_csv.str());
  std::vector<StampedPose> camera;  // in frame order
  for (const auto& [frame, pose] : camera_of_frame) camera.push_back(pose);
  WriteFileAtomic(dir / "camera.txt",
                  FormatTumTrajectory(camera, "world_from_camera (static map 0, online)"));
  for (const auto& [m, traj] : objects) {
    if (m == 0) continue;
    WriteFileAtomic(dir / "objects" / (std::to_string(m) + ".txt"),
                    FormatTumTrajectory(traj, "camera_from_objectmap of map " + std::to_string(m)));
  }
  // Where each detected object stood before it moved (Pipeline::ObjectHistories), for the
  // frames before its map existed in which the camera was localised: not online estimates.
  for (const ObjectHistory& h : pipe.ObjectHistories()) {
    std::vector<StampedPose> traj;
    for (int j = h.first_frame; j <= h.last_still_frame; ++j) {
      auto it = camera_of_frame.find(j);
      if (it == camera_of_frame.end()) continue;
      traj.push_back({it->second.timestamp, it->second.pose.Inverse() * h.static_from_objectmap});
    }
    if (traj.empty()) continue;
    if (ro.progress) {
      const std::string fitted = std::to_string(h.refit_inliers) + " of the " +
                                 std::to_string(h.history_points) +
                                 " static landmarks at its old place";
      const std::string agreed = std::to_string(h.evidence_fitting) + " of the detection's " +
                                 std::to_string(h.evidence) + " outliers";
      std::string how = "the detection's motion";
      if (h.refitted) {
        how = "refitted to " + fitted +
              (h.evidence >= kMinGuardEvidence ? " (agreeing with " + agreed + ")"
                                               : " (not checked: the detection kept " +
                                                     std::to_string(h.evidence) + " outliers)");
      } else if (h.refit_rejected) {
        how += " (a refit to " + fitted + " agreed with only " + agreed + ": rejected)";
      } else if (h.history_points > 0) {
        how += " (a refit fitted " + fitted + ")";
      }
      LogInfo("objects_history of map ", h.map, ": frames ", h.first_frame, "-", h.last_still_frame,
              " (created at ", h.created_frame, "), ", how);
    }
    fs::create_directories(dir / "objects_history");
    WriteFileAtomic(
        dir / "objects_history" / (std::to_string(h.map) + ".txt"),
        FormatTumTrajectory(traj, "camera_from_objectmap of map " + std::to_string(h.map) +
                                      " before its detection (where it stood in the "
                                      "static map; not online)"));
  }
  WriteFileAtomic(dir / "labels.csv", labels_csv.str());
  WriteFileAtomic(dir / "map_stats.csv", stats_csv.str());
  WriteFileAtomic(dir / "timings.csv", timings_csv.str());

  std::ostringstream landmarks;
  landmarks << "map,landmark,kind,first_frame,u,v\n";
  for (const Map& map : pipe.maps()) {
    std::vector<StampedPose> kfs;
    for (const Keyframe& kf : map.keyframes()) kfs.push_back({kf.timestamp, kf.map_from_camera});
    WriteFileAtomic(dir / "keyframes" / (std::to_string(map.id()) + ".txt"),
                    FormatTumTrajectory(kfs, "map_from_camera of map " + std::to_string(map.id()) +
                                                 " (after bundle adjustment)"));
    Mesh cloud;
    for (const auto& [id, p] : map.points()) {
      landmarks << map.id() << "," << id << ",point," << p.first_frame << "," << Num(p.u) << ","
                << Num(p.v) << "\n";
      cloud.vertices.push_back(p.p_in_map.cast<float>());
    }
    for (const auto& [id, p] : map.planes()) {
      landmarks << map.id() << "," << id << ",plane," << p.first_frame << "," << Num(p.u) << ","
                << Num(p.v) << "\n";
    }
    WritePly(dir / "maps" / (std::to_string(map.id()) + ".ply"), cloud);
  }
  WriteFileAtomic(dir / "landmarks.csv", landmarks.str());

  sum.frames = n;
  sum.maps = static_cast<int>(pipe.maps().size());
  sum.wall_time_s = wall.ElapsedMs() / 1000.0;
  sum.peak_rss_mb = PeakRssMb();
  WriteFileAtomic(dir / "runtime.json",
                  DumpJson(Json{{"peak_rss_mb", sum.peak_rss_mb},
                                {"wall_time_s", sum.wall_time_s},
                                {"host_probe_ms", 0.5 * (probe_before_ms + probe_after_ms)},
                                {"host_probe_ms_before", probe_before_ms},
                                {"host_probe_ms_after", probe_after_ms},
                                {"host_probe_version", kHostProbeVersion},
                                {"cpu_steal_pct", steal_pct < 0 ? Json() : Json(steal_pct)}}));
  staged.Commit();
  return sum;
}

}  // namespace jr
