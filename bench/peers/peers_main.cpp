// jointrecon-peers: other systems' RGB-D odometry, chained frame to frame over a jointrecon
// sequence, written as a run folder (docs/run-folder.md) that `jointrecon eval` scores by the same
// code as this method (issue 9, docs/peers.md). Its own executable: Open3D pulls OpenGL/GLFW,
// which must never share a process with the OSMesa renderer; it links only jr_core/jr_geometry/
// jr_io, OpenCV (rgbd) and Open3D. Open3D headers are included in this file only.
//
// Methods:
//   open3d-hybrid   open3d::pipelines::odometry::ComputeRGBDOdometry,
//   RGBDOdometryJacobianFromHybridTerm opencv-rgbd     cv::rgbd::RgbdOdometry     (photometric,
//   Steinbruecker et al. 2011) opencv-icp      cv::rgbd::ICPOdometry      (point-to-plane ICP on
//   depth only) opencv-rgbdicp  cv::rgbd::RgbdICPOdometry  (both terms)
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/odometry/Odometry.h>
#include <open3d/pipelines/odometry/OdometryOption.h>
#include <open3d/pipelines/odometry/RGBDOdometryJacobian.h>
#include <open3d/utility/Logging.h>
#include <sys/resource.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/rgbd/depth.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/provenance.h"
#include "core/timer.h"
#include "io/json.h"
#include "io/sequence.h"
#include "io/tum.h"

namespace jr::peers {
namespace {

constexpr const char* kUsage =
    "usage: jointrecon-peers SEQ --out RUN --method M [--frames N] [--init identity|velocity]\n"
    "                        [--force] [--quiet]\n"
    "\n"
    "Runs another system's RGB-D odometry frame to frame over a jointrecon sequence and writes a\n"
    "run folder (camera.txt, frames.csv, timings.csv, config.json, runtime.json) for\n"
    "`jointrecon eval RUN --gt SEQ`. world = the first camera frame. A failed frame is `lost`:\n"
    "its pose is carried over from the previous frame (zero motion) and the chain goes on.\n"
    "\n"
    "methods:\n"
    "  open3d-hybrid   Open3D ComputeRGBDOdometry, hybrid photometric + depth Jacobian\n"
    "  opencv-rgbd     OpenCV contrib cv::rgbd::RgbdOdometry (photometric)\n"
    "  opencv-icp      OpenCV contrib cv::rgbd::ICPOdometry (depth, point-to-plane)\n"
    "  opencv-rgbdicp  OpenCV contrib cv::rgbd::RgbdICPOdometry (both)\n"
    "\n"
    "options:\n"
    "  --out RUN       run folder to write (must not exist unless --force)\n"
    "  --method M      one of the methods above\n"
    "  --frames N      only the first N frames\n"
    "  --init I        initial guess of each step: identity (default, the peers' own default)\n"
    "                  or velocity (the previous step's motion)\n"
    "  --force         replace RUN if it exists\n"
    "  --quiet         no progress output\n"
    "  --help          show this help\n"
    "exit codes: 0 done, 1 bad input, 2 bad usage\n";

// One odometry step: the motion prev_from_cur of the current frame relative to the previous one.
class Peer {
 public:
  virtual ~Peer() = default;
  // Takes the frame (BGR CV_8UC3, depth CV_32FC1 metres). Returns false for the first frame and on
  // failure; otherwise sets *prev_from_cur. init is the initial guess of prev_from_cur.
  virtual bool Step(const RgbdFrame& f, const Eigen::Matrix4d& init,
                    Eigen::Matrix4d* prev_from_cur) = 0;
  virtual Json Parameters() const = 0;
};

class Open3dHybrid : public Peer {
 public:
  explicit Open3dHybrid(const Intrinsics& in)
      : intr_(in.width, in.height, in.fx, in.fy, in.cx, in.cy) {}

  bool Step(const RgbdFrame& f, const Eigen::Matrix4d& init,
            Eigen::Matrix4d* prev_from_cur) override {
    auto cur = ToOpen3d(f);
    bool ok = false;
    if (prev_) {
      // source = current, target = previous: the result maps source points into the target.
      const auto [success, target_from_source, info] =
          open3d::pipelines::odometry::ComputeRGBDOdometry(
              *cur, *prev_, intr_, init,
              open3d::pipelines::odometry::RGBDOdometryJacobianFromHybridTerm(), option_);
      (void)info;
      ok = success && target_from_source.allFinite();
      if (ok) *prev_from_cur = target_from_source;
    }
    prev_ = std::move(cur);
    return ok;
  }

  Json Parameters() const override {
    return Json{{"library", "Open3D 0.16 (Debian libopen3d-dev)"},
                {"function", "open3d::pipelines::odometry::ComputeRGBDOdometry"},
                {"jacobian", "RGBDOdometryJacobianFromHybridTerm"},
                {"iteration_number_per_pyramid_level", option_.iteration_number_per_pyramid_level_},
                {"depth_diff_max", option_.depth_diff_max_},
                {"depth_min", option_.depth_min_},
                {"depth_max", option_.depth_max_},
                {"intensity", "BGR -> gray (0.299 R + 0.587 G + 0.114 B) / 255, float"}};
  }

 private:
  static std::shared_ptr<open3d::geometry::RGBDImage> ToOpen3d(const RgbdFrame& f) {
    cv::Mat gray, grayf;
    cv::cvtColor(f.rgb, gray, cv::COLOR_BGR2GRAY);
    gray.convertTo(grayf, CV_32F, 1.0 / 255.0);
    open3d::geometry::Image color, depth;
    color.Prepare(grayf.cols, grayf.rows, 1, 4);
    depth.Prepare(f.depth.cols, f.depth.rows, 1, 4);
    for (int r = 0; r < grayf.rows; ++r) {
      std::memcpy(color.data_.data() + static_cast<size_t>(r) * grayf.cols * 4, grayf.ptr(r),
                  static_cast<size_t>(grayf.cols) * 4);
      std::memcpy(depth.data_.data() + static_cast<size_t>(r) * f.depth.cols * 4, f.depth.ptr(r),
                  static_cast<size_t>(f.depth.cols) * 4);
    }
    return std::make_shared<open3d::geometry::RGBDImage>(color, depth);
  }

  open3d::camera::PinholeCameraIntrinsic intr_;
  open3d::pipelines::odometry::OdometryOption option_;  // library defaults
  std::shared_ptr<open3d::geometry::RGBDImage> prev_;
};

class OpenCvRgbd : public Peer {
 public:
  OpenCvRgbd(const std::string& method, const Intrinsics& in) : method_(method) {
    const cv::Mat K = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
    if (method == "opencv-rgbd") {
      odo_ = cv::rgbd::RgbdOdometry::create(K);
    } else if (method == "opencv-icp") {
      odo_ = cv::rgbd::ICPOdometry::create(K);
    } else {
      odo_ = cv::rgbd::RgbdICPOdometry::create(K);
    }
  }

  bool Step(const RgbdFrame& f, const Eigen::Matrix4d& init,
            Eigen::Matrix4d* prev_from_cur) override {
    cv::Mat gray;
    cv::cvtColor(f.rgb, gray, cv::COLOR_BGR2GRAY);
    cv::Ptr<cv::rgbd::OdometryFrame> cur =
        cv::rgbd::OdometryFrame::create(gray, f.depth.clone(), cv::Mat(), cv::Mat(), -1);
    odo_->prepareFrameCache(cur, cv::rgbd::OdometryFrame::CACHE_ALL);
    bool ok = false;
    if (prev_) {
      // src = current, dst = previous: dst_p = Rt * src_p, so Rt = prev_from_cur.
      cv::Mat init_rt;
      cv::eigen2cv(init, init_rt);
      cv::Mat rt;
      ok = odo_->compute(cur, prev_, rt, init_rt);
      if (ok) {
        Eigen::Matrix4d m;
        cv::cv2eigen(rt, m);
        ok = m.allFinite();
        if (ok) *prev_from_cur = m;
      }
    }
    prev_ = cur;
    return ok;
  }

  Json Parameters() const override {
    Json p{{"library", "OpenCV 4.6 contrib rgbd (Debian libopencv-contrib-dev)"},
           {"class", method_ == "opencv-rgbd"  ? "cv::rgbd::RgbdOdometry"
                     : method_ == "opencv-icp" ? "cv::rgbd::ICPOdometry"
                                               : "cv::rgbd::RgbdICPOdometry"},
           {"constructor", "create(K) with every other parameter at its default"},
           {"image", "BGR -> gray CV_8UC1"}};
    // The parameters the library reports (cv::Algorithm getters, defaults when unset).
    if (auto r = odo_.dynamicCast<cv::rgbd::RgbdOdometry>()) {
      p["min_depth"] = r->getMinDepth();
      p["max_depth"] = r->getMaxDepth();
      p["max_depth_diff"] = r->getMaxDepthDiff();
      p["max_points_part"] = r->getMaxPointsPart();
      p["max_translation"] = r->getMaxTranslation();
      p["max_rotation_deg"] = r->getMaxRotation();
      p["iter_counts"] = MatToVector(r->getIterationCounts());
      p["min_gradient_magnitudes"] = MatToVector(r->getMinGradientMagnitudes());
    } else if (auto i = odo_.dynamicCast<cv::rgbd::ICPOdometry>()) {
      p["min_depth"] = i->getMinDepth();
      p["max_depth"] = i->getMaxDepth();
      p["max_depth_diff"] = i->getMaxDepthDiff();
      p["max_points_part"] = i->getMaxPointsPart();
      p["max_translation"] = i->getMaxTranslation();
      p["max_rotation_deg"] = i->getMaxRotation();
      p["iter_counts"] = MatToVector(i->getIterationCounts());
    } else if (auto b = odo_.dynamicCast<cv::rgbd::RgbdICPOdometry>()) {
      p["min_depth"] = b->getMinDepth();
      p["max_depth"] = b->getMaxDepth();
      p["max_depth_diff"] = b->getMaxDepthDiff();
      p["max_points_part"] = b->getMaxPointsPart();
      p["max_translation"] = b->getMaxTranslation();
      p["max_rotation_deg"] = b->getMaxRotation();
      p["iter_counts"] = MatToVector(b->getIterationCounts());
      p["min_gradient_magnitudes"] = MatToVector(b->getMinGradientMagnitudes());
    }
    return p;
  }

 private:
  static std::vector<double> MatToVector(const cv::Mat& m) {
    std::vector<double> v;
    if (m.empty()) return v;
    cv::Mat d;
    m.convertTo(d, CV_64F);
    d = d.reshape(1, 1);
    for (int k = 0; k < d.cols; ++k) v.push_back(d.at<double>(0, k));
    return v;
  }

  std::string method_;
  cv::Ptr<cv::rgbd::Odometry> odo_;
  cv::Ptr<cv::rgbd::OdometryFrame> prev_;
};

double PeakRssMb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // KiB on Linux
}

std::string Ms(double ms) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", ms);
  return b;
}

struct Args {
  std::string seq, out, method, init = "identity";
  int frames = -1;
  bool force = false, quiet = false;
};

// Returns 0 when parsed, 2 on bad usage (message printed), -1 for --help.
int ParseArgs(int argc, char** argv, Args* a) {
  auto need = [&](int& i, const char* name) -> const char* {
    if (i + 1 >= argc) {
      std::cerr << "jointrecon-peers: " << name << " needs a value (see --help)\n";
      return nullptr;
    }
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "--help" || s == "-h") {
      std::cout << kUsage;
      return -1;
    } else if (s == "--out") {
      const char* v = need(i, "--out");
      if (!v) return 2;
      a->out = v;
    } else if (s == "--method") {
      const char* v = need(i, "--method");
      if (!v) return 2;
      a->method = v;
    } else if (s == "--init") {
      const char* v = need(i, "--init");
      if (!v) return 2;
      a->init = v;
    } else if (s == "--frames") {
      const char* v = need(i, "--frames");
      if (!v) return 2;
      char* end = nullptr;
      const long n = std::strtol(v, &end, 10);
      if (!end || *end != '\0' || n <= 0 || n > 10000000) {
        std::cerr << "jointrecon-peers: --frames: expected a positive integer, got '" << v << "'\n";
        return 2;
      }
      a->frames = static_cast<int>(n);
    } else if (s == "--force") {
      a->force = true;
    } else if (s == "--quiet") {
      a->quiet = true;
    } else if (!s.empty() && s[0] == '-') {
      std::cerr << "jointrecon-peers: unknown option " << s << " (see --help)\n";
      return 2;
    } else if (a->seq.empty()) {
      a->seq = s;
    } else {
      std::cerr << "jointrecon-peers: unexpected argument " << s << " (see --help)\n";
      return 2;
    }
  }
  if (a->seq.empty() || a->out.empty() || a->method.empty()) {
    std::cerr << "jointrecon-peers: SEQ, --out and --method are required (see --help)\n";
    return 2;
  }
  if (a->method != "open3d-hybrid" && a->method != "opencv-rgbd" && a->method != "opencv-icp" &&
      a->method != "opencv-rgbdicp") {
    std::cerr << "jointrecon-peers: --method: unknown method '" << a->method
              << "' (open3d-hybrid, opencv-rgbd, opencv-icp, opencv-rgbdicp)\n";
    return 2;
  }
  if (a->init != "identity" && a->init != "velocity") {
    std::cerr << "jointrecon-peers: --init: expected identity or velocity, got '" << a->init
              << "'\n";
    return 2;
  }
  return 0;
}

int Run(const Args& a) {
  Timer wall;
  if (!fs::is_directory(a.seq)) throw Error("sequence folder not found: " + a.seq);
  const Sequence seq = Sequence::Open(a.seq);
  const Intrinsics& in = seq.info().intrinsics;
  std::unique_ptr<Peer> peer;
  if (a.method == "open3d-hybrid") {
    peer = std::make_unique<Open3dHybrid>(in);
  } else {
    peer = std::make_unique<OpenCvRgbd>(a.method, in);
  }
  const int n = a.frames > 0 ? std::min(a.frames, seq.NumFrames()) : seq.NumFrames();

  StagedDir staged(a.out, a.force);
  const fs::path& dir = staged.path();
  std::ostringstream frames_csv, timings_csv;
  frames_csv << "frame,timestamp,status,reason\n";
  timings_csv << "frame,convert_and_odometry,total\n";
  std::vector<StampedPose> camera;
  Rigid3 world_from_cur = Rigid3::Identity();
  Eigen::Matrix4d last_step = Eigen::Matrix4d::Identity();
  int ok = 0, lost = 0, skipped = 0;
  bool have_prev = false;
  for (int i = 0; i < n; ++i) {
    const double ts = seq.frame(i).timestamp;
    const std::string tss = FormatTimestamp(ts);
    RgbdFrame f;
    try {
      f = seq.Load(i);
    } catch (const Error& e) {
      std::string reason = std::string("unreadable input: ") + e.what();
      for (char& c : reason) {
        if (c == '\n' || c == '\r') c = ' ';
      }
      frames_csv << i << "," << tss << ",skipped," << reason << "\n";
      ++skipped;
      continue;  // the next readable frame is registered to the last readable one
    }
    Timer t;
    const Eigen::Matrix4d init = a.init == "velocity" ? last_step : Eigen::Matrix4d::Identity();
    Eigen::Matrix4d step = Eigen::Matrix4d::Identity();
    const bool success = peer->Step(f, init, &step);
    const double ms = t.ElapsedMs();
    std::string status = "ok", reason;
    if (!have_prev) {
      // The first frame defines the world.
      have_prev = true;
    } else if (success) {
      const Eigen::Matrix3d R = step.topLeftCorner<3, 3>();
      // Re-orthonormalise (the libraries return a 4x4 built from an exponential map).
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d Ro = svd.matrixU() * svd.matrixV().transpose();
      if (Ro.determinant() < 0) Ro = -Ro;
      world_from_cur = world_from_cur * Rigid3(Ro, step.topRightCorner<3, 1>());
      last_step = step;
    } else {
      status = "lost";
      reason = "odometry failed (pose carried over from the previous frame)";
      last_step = Eigen::Matrix4d::Identity();
    }
    frames_csv << i << "," << tss << "," << status << "," << reason << "\n";
    if (status == "ok") {
      camera.push_back({ts, world_from_cur});
      ++ok;
    } else {
      ++lost;
    }
    timings_csv << i << "," << Ms(ms) << "," << Ms(ms) << "\n";
    if (!a.quiet && ((i + 1) % 20 == 0 || i + 1 == n)) {
      std::cerr << "[info] peers " << a.method << ": " << (i + 1) << "/" << n << " frames\n";
    }
  }

  Json config{{"peer", a.method}, {"init", a.init},
              {"frames", n},      {"parameters", peer->Parameters()},
              {"seed", nullptr},  {"sequence", {{"path", a.seq}, {"checksum", seq.Checksum()}}}};
  std::string commit = GitCommitOf(ExeDir());
  if (commit.empty()) commit = GitCommitOf(fs::current_path());
  config["git_commit"] = commit.empty() ? Json(nullptr) : Json(commit);
  WriteFileAtomic(dir / "config.json", DumpJson(config));
  WriteFileAtomic(dir / "frames.csv", frames_csv.str());
  WriteFileAtomic(dir / "timings.csv", timings_csv.str());
  WriteFileAtomic(dir / "camera.txt",
                  FormatTumTrajectory(camera, "world_from_camera (" + a.method +
                                                  ", chained frame to frame, world = frame 0)"));
  const double wall_s = wall.ElapsedMs() / 1000.0;
  WriteFileAtomic(dir / "runtime.json",
                  DumpJson(Json{{"peak_rss_mb", PeakRssMb()}, {"wall_time_s", wall_s}}));
  staged.Commit();
  if (!a.quiet) {
    std::cerr << "[info] peers " << a.method << ": frames " << n << " (ok " << ok << ", lost "
              << lost << ", skipped " << skipped << "), " << wall_s << " s -> " << a.out << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace jr::peers

int main(int argc, char** argv) {
  // The same allocator setting as jointrecon, so the fps columns compare like with like.
  jr::TuneAllocatorForFrames();
  jr::peers::Args a;
  const int rc = jr::peers::ParseArgs(argc, argv, &a);
  if (rc == -1) return 0;
  if (rc != 0) return rc;
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  try {
    return jr::peers::Run(a);
  } catch (const std::exception& e) {
    std::cerr << "jointrecon-peers: " << e.what() << "\n";
    return 1;
  }
}
