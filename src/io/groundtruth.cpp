#include "io/groundtruth.h"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "io/image.h"
#include "io/tum.h"

namespace jr {
namespace fs = std::filesystem;

namespace {

std::vector<std::optional<Rigid3>> PosesPerFrame(const Sequence& seq,
                                                 const std::vector<StampedPose>& traj,
                                                 double max_gap) {
  std::vector<std::optional<Rigid3>> out(static_cast<size_t>(seq.NumFrames()));
  for (int i = 0; i < seq.NumFrames(); ++i) {
    out[static_cast<size_t>(i)] = InterpolatePose(traj, seq.frame(i).timestamp, max_gap);
  }
  return out;
}

}  // namespace

bool GroundTruth::HasMasks() const {
  for (const auto& m : mask_paths) {
    if (!m.empty()) return true;
  }
  return false;
}

cv::Mat GroundTruth::LoadMask(int frame, const Intrinsics& intr) const {
  JR_CHECK(frame >= 0 && static_cast<size_t>(frame) < mask_paths.size() &&
               !mask_paths[static_cast<size_t>(frame)].empty(),
           (dir / "mask.txt").string(), ": no mask for frame ", frame);
  return ReadImageChecked(dir / mask_paths[static_cast<size_t>(frame)], CV_16UC1, intr);
}

GroundTruth LoadGroundTruth(const Sequence& seq, double max_gap) {
  GroundTruth gt;
  gt.dir = seq.dir();
  const fs::path gtf = seq.dir() / "groundtruth.txt";
  if (fs::exists(gtf))
    gt.world_from_camera = PosesPerFrame(seq, ReadTumTrajectory(gtf), max_gap);
  else
    gt.world_from_camera.assign(static_cast<size_t>(seq.NumFrames()), std::nullopt);
  for (const auto& o : seq.info().objects) {
    const fs::path of = seq.dir() / "objects" / (std::to_string(o.id) + ".txt");
    if (fs::exists(of))
      gt.world_from_object[o.id] = PosesPerFrame(seq, ReadTumTrajectory(of), max_gap);
  }
  gt.mask_paths.assign(static_cast<size_t>(seq.NumFrames()), "");
  const fs::path mf = seq.dir() / "mask.txt";
  if (fs::exists(mf)) {
    const auto masks = ReadTumList(mf);
    std::vector<double> ta, tb;
    for (const auto& f : seq.frames()) ta.push_back(f.timestamp);
    for (const auto& m : masks) tb.push_back(m.timestamp);
    for (const auto& [i, j] : AssociateTimestamps(ta, tb, 1e-4)) gt.mask_paths[i] = masks[j].path;
  }
  return gt;
}

SequenceWriter::SequenceWriter(const fs::path& dir, SequenceInfo info)
    : dir_(dir), info_(std::move(info)) {
  for (const char* sub : {"rgb", "depth", "mask", "objects", "models"})
    fs::create_directories(dir_ / sub);
}

void SequenceWriter::AddFrame(double timestamp, const cv::Mat& bgr, const cv::Mat& depth16,
                              const cv::Mat& mask16, const Rigid3& world_from_camera,
                              const std::map<int, Rigid3>& world_from_object) {
  JR_CHECK(bgr.type() == CV_8UC3 && depth16.type() == CV_16UC1, "SequenceWriter: bad image types");
  char name[32];
  std::snprintf(name, sizeof name, "%06d.png", n_);
  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 1};
  auto write = [&](const std::string& sub, const cv::Mat& img) {
    const fs::path p = dir_ / sub / name;
    WriteImage(p, img, png);
  };
  write("rgb", bgr);
  write("depth", depth16);
  rgb_.push_back({timestamp, std::string("rgb/") + name});
  depth_.push_back({timestamp, std::string("depth/") + name});
  if (!mask16.empty()) {
    JR_CHECK(mask16.type() == CV_16UC1, "SequenceWriter: mask must be 16-bit");
    write("mask", mask16);
    mask_.push_back({timestamp, std::string("mask/") + name});
  }
  cam_.push_back({timestamp, world_from_camera});
  for (const auto& [id, pose] : world_from_object) obj_[id].push_back({timestamp, pose});
  ++n_;
}

void SequenceWriter::Finish() {
  WriteFileAtomic(dir_ / "rgb.txt", FormatTumList(rgb_, "color images"));
  WriteFileAtomic(dir_ / "depth.txt", FormatTumList(depth_, "depth maps"));
  if (!mask_.empty())
    WriteFileAtomic(dir_ / "mask.txt", FormatTumList(mask_, "instance masks (16-bit, 0 = static)"));
  WriteFileAtomic(dir_ / "groundtruth.txt",
                  FormatTumTrajectory(cam_, "ground truth world_from_camera"));
  for (const auto& [id, traj] : obj_) {
    WriteFileAtomic(
        dir_ / "objects" / (std::to_string(id) + ".txt"),
        FormatTumTrajectory(traj, "ground truth world_from_object, object " + std::to_string(id)));
  }
  WriteFileAtomic(dir_ / "sequence.json", DumpJson(SequenceInfoToJson(info_)));
}

}  // namespace jr
