#include "io/sequence.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "io/hash.h"
#include "io/tum.h"

namespace jr {
namespace fs = std::filesystem;

namespace {

void CheckRelativePath(const std::string& p, const std::string& where) {
  const fs::path path(p);
  JR_CHECK(!path.is_absolute(), where, ": path '", p, "' must be relative to the sequence folder");
  for (const auto& part : path) {
    JR_CHECK(part != "..", where, ": path '", p, "' escapes the sequence folder");
  }
}

Intrinsics ParseIntrinsics(JsonFields f) {
  Intrinsics k;
  k.fx = f.Number("fx");
  k.fy = f.Number("fy");
  k.cx = f.Number("cx");
  k.cy = f.Number("cy");
  k.width = static_cast<int>(f.Int("width"));
  k.height = static_cast<int>(f.Int("height"));
  f.Finish();
  JR_CHECK(k.width >= 8 && k.width <= 8192, f.Where("width"), ": ", k.width,
           " is outside [8, 8192] pixels");
  JR_CHECK(k.height >= 8 && k.height <= 8192, f.Where("height"), ": ", k.height,
           " is outside [8, 8192] pixels");
  JR_CHECK(k.fx > 0 && k.fy > 0, f.where(), ": fx and fy must be positive");
  return k;
}

}  // namespace

SequenceInfo ParseSequenceJson(const Json& j, const std::string& source) {
  SequenceInfo info;
  info.has_sequence_json = true;
  JsonFields f(j, source);
  const std::string format = f.String("format");
  JR_CHECK(format == kSequenceFormat, f.Where("format"), ": '", format, "' is not '",
           kSequenceFormat, "'");
  info.intrinsics = ParseIntrinsics(f.Object("intrinsics"));
  info.depth_scale = f.Number("depth_scale", 5000.0);
  JR_CHECK(info.depth_scale > 0, f.Where("depth_scale"), ": must be positive");
  info.fps = f.Number("fps", 30.0);
  JR_CHECK(info.fps > 0, f.Where("fps"), ": must be positive");
  if (f.Has("source")) info.source = f.Raw("source");
  if (f.Has("objects")) {
    const Json& objs = f.Raw("objects");
    JR_CHECK(objs.is_array(), f.Where("objects"), ": expected an array");
    for (size_t i = 0; i < objs.size(); ++i) {
      JsonFields o(objs[i], f.Where("objects") + "[" + std::to_string(i) + "]");
      ObjectInfo oi;
      oi.id = static_cast<int>(o.Int("id"));
      JR_CHECK(oi.id > 0 && oi.id < 65535, o.Where("id"), ": must be in [1, 65534]");
      oi.name = o.String("name", "object" + std::to_string(oi.id));
      oi.model = o.String("model");
      CheckRelativePath("models/" + oi.model + ".ply", o.Where("model"));
      oi.moves_from_frame = static_cast<int>(o.Int("moves_from_frame", 0));
      o.Finish();
      for (const auto& prev : info.objects) {
        JR_CHECK(prev.id != oi.id, o.Where("id"), ": duplicate object id ", oi.id);
      }
      info.objects.push_back(oi);
    }
  }
  f.Finish();
  return info;
}

Json SequenceInfoToJson(const SequenceInfo& info) {
  Json j;
  j["format"] = kSequenceFormat;
  const Intrinsics& k = info.intrinsics;
  j["intrinsics"] = {{"fx", k.fx}, {"fy", k.fy},       {"cx", k.cx},
                     {"cy", k.cy}, {"width", k.width}, {"height", k.height}};
  j["depth_scale"] = info.depth_scale;
  j["fps"] = info.fps;
  j["source"] = info.source;
  j["objects"] = Json::array();
  for (const auto& o : info.objects) {
    j["objects"].push_back({{"id", o.id},
                            {"name", o.name},
                            {"model", o.model},
                            {"moves_from_frame", o.moves_from_frame}});
  }
  return j;
}

Sequence Sequence::Open(const fs::path& dir, const SequenceOptions& options) {
  Sequence s;
  s.dir_ = dir;
  JR_CHECK(fs::is_directory(dir), dir.string(), ": sequence folder does not exist");
  const fs::path sj = dir / "sequence.json";
  if (fs::exists(sj)) {
    s.info_ = ParseSequenceJson(LoadJsonFile(sj), sj.string());
  } else {
    s.info_.intrinsics = options.intrinsics;
    s.info_.depth_scale = options.depth_scale;
  }
  const fs::path rgb_list = dir / "rgb.txt", depth_list = dir / "depth.txt";
  JR_CHECK(fs::exists(rgb_list), rgb_list.string(), ": missing (every sequence needs rgb.txt)");
  JR_CHECK(fs::exists(depth_list), depth_list.string(),
           ": missing (every sequence needs depth.txt)");
  const auto rgb = ReadTumList(rgb_list);
  const auto depth = ReadTumList(depth_list);
  for (size_t i = 0; i < rgb.size(); ++i) CheckRelativePath(rgb[i].path, rgb_list.string());
  for (size_t i = 0; i < depth.size(); ++i) CheckRelativePath(depth[i].path, depth_list.string());
  std::vector<double> ta, tb;
  for (const auto& e : rgb) ta.push_back(e.timestamp);
  for (const auto& e : depth) tb.push_back(e.timestamp);
  const auto pairs = AssociateTimestamps(ta, tb, options.max_assoc_dt);
  JR_CHECK(!pairs.empty() || rgb.empty(), dir.string(),
           ": no rgb timestamp has a depth timestamp within ", options.max_assoc_dt, " s");
  for (const auto& [i, j] : pairs) {
    FrameEntry fe;
    fe.index = static_cast<int>(s.frames_.size());
    fe.timestamp = rgb[i].timestamp;
    fe.depth_timestamp = depth[j].timestamp;
    fe.rgb_path = rgb[i].path;
    fe.depth_path = depth[j].path;
    s.frames_.push_back(fe);
  }
  return s;
}

cv::Mat ReadImageChecked(const fs::path& path, int expected_type, const Intrinsics& intr) {
  JR_CHECK(fs::exists(path), path.string(), ": image file is missing");
  cv::Mat img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  JR_CHECK(!img.empty(), path.string(), ": cannot decode image (corrupt or not an image)");
  if (expected_type == CV_8UC3) {
    if (img.type() == CV_8UC4) {
      cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
    } else if (img.type() == CV_8UC1) {
      cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
    }
  }
  JR_CHECK(img.type() == expected_type, path.string(), ": unexpected pixel type (",
           expected_type == CV_16UC1 ? "expected 16-bit single channel" : "expected 8-bit colour",
           ")");
  JR_CHECK(img.cols == intr.width && img.rows == intr.height, path.string(), ": image is ",
           img.cols, "x", img.rows, " but the intrinsics say ", intr.width, "x", intr.height);
  return img;
}

RgbdFrame Sequence::Load(int i) const {
  const FrameEntry& fe = frame(i);
  RgbdFrame f;
  f.rgb = ReadImageChecked(dir_ / fe.rgb_path, CV_8UC3, info_.intrinsics);
  cv::Mat d16 = ReadImageChecked(dir_ / fe.depth_path, CV_16UC1, info_.intrinsics);
  d16.convertTo(f.depth, CV_32F, 1.0 / info_.depth_scale);
  return f;
}

std::string Sequence::Checksum() const {
  Hasher h;
  const fs::path sj = dir_ / "sequence.json";
  if (fs::exists(sj)) h.Update(ReadFileToString(sj));
  h.Update(ReadFileToString(dir_ / "rgb.txt"));
  h.Update(ReadFileToString(dir_ / "depth.txt"));
  for (const auto& fe : frames_) {
    for (const auto& p : {fe.rgb_path, fe.depth_path}) {
      std::error_code ec;
      if (fs::exists(dir_ / p, ec))
        h.Update(ReadFileToString(dir_ / p));
      else
        h.Update("missing:" + p);
    }
  }
  return h.HexDigest();
}

}  // namespace jr
