#include "eval/run_folder.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <set>
#include <string_view>

#include "core/error.h"
#include "core/fs.h"
#include "core/strings.h"

namespace jr::eval {
namespace fs = std::filesystem;

namespace {

// Walks the lines of a CSV text with a fixed header; fields are split on ',' (no quoting: the
// run-folder files hold no commas inside fields, frames.csv's free-text reason being the last
// column takes the rest of the line).
class CsvLines {
 public:
  CsvLines(const std::string& text, std::string source) : text_(text), source_(std::move(source)) {}

  // Reads the first line; returns it trimmed. Throws on an empty file.
  std::string_view Header() {
    std::string_view line;
    JR_CHECK(Next(&line), source_, ": empty file (expected a header line)");
    return line;
  }
  void ExpectHeader(const char* expected) {
    const std::string_view h = Header();
    JR_CHECK(h == expected, source_, ":1: header is '", h, "', expected '", expected, "'");
  }
  // Next non-empty line, without the trailing '\r'. Returns false at the end.
  bool Next(std::string_view* line) {
    while (pos_ < text_.size()) {
      size_t e = text_.find('\n', pos_);
      if (e == std::string::npos) e = text_.size();
      std::string_view l(text_.data() + pos_, e - pos_);
      pos_ = e + 1;
      ++line_no_;
      if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
      if (Trim(l).empty()) continue;
      *line = l;
      return true;
    }
    return false;
  }
  // Splits into exactly n fields (the last one takes the rest when rest_in_last).
  void Split(std::string_view line, size_t n, std::vector<std::string_view>* out,
             bool rest_in_last = false) {
    out->clear();
    size_t b = 0;
    while (out->size() + 1 < n) {
      const size_t c = line.find(',', b);
      if (c == std::string_view::npos) break;
      out->push_back(line.substr(b, c - b));
      b = c + 1;
    }
    out->push_back(line.substr(b));
    const bool ok =
        out->size() == n && (rest_in_last || out->back().find(',') == std::string_view::npos);
    JR_CHECK(ok, Where(), ": expected ", n, " comma-separated fields");
  }
  std::string Where() const { return source_ + ":" + std::to_string(line_no_); }

  double Double(std::string_view s, const char* column) const {
    s = Trim(s);
    double v = 0.0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    JR_CHECK(r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v), Where(),
             ": column ", column, ": '", s, "' is not a finite number");
    return v;
  }
  long long Int(std::string_view s, const char* column) const {
    s = Trim(s);
    long long v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    JR_CHECK(r.ec == std::errc() && r.ptr == s.data() + s.size(), Where(), ": column ", column,
             ": '", s, "' is not an integer");
    return v;
  }
  int Count(std::string_view s, const char* column) const {
    const long long v = Int(s, column);
    JR_CHECK(v >= 0 && v < (1LL << 31), Where(), ": column ", column, ": ", v, " out of range");
    return static_cast<int>(v);
  }
  int MapId(std::string_view s, const char* column) const {
    const long long v = Int(s, column);
    JR_CHECK(v >= -1 && v < 65535, Where(), ": column ", column, ": map id ", v,
             " out of range (-1 none, 0 static, 1..65534 objects)");
    return static_cast<int>(v);
  }

 private:
  const std::string& text_;
  std::string source_;
  size_t pos_ = 0;
  int line_no_ = 0;
};

// One read into a string of the file's size: labels.csv runs to tens of megabytes, where a
// stream-buffer copy costs as much as parsing it.
std::optional<std::string> ReadIfExists(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) return std::nullopt;
  std::FILE* f = std::fopen(p.c_str(), "rb");
  JR_CHECK(f != nullptr, p.string(), ": cannot open for reading");
  std::string out;
  const auto size = fs::file_size(p, ec);
  if (!ec) out.resize(static_cast<size_t>(size));
  const size_t n = out.empty() ? 0 : std::fread(out.data(), 1, out.size(), f);
  const bool bad = std::ferror(f) != 0 || n != out.size();
  std::fclose(f);
  JR_CHECK(!bad, p.string(), ": read error");
  return out;
}

// Files named <integer>.<ext> in a folder, by that integer; other names become warnings.
std::map<int, fs::path> NumberedFiles(const fs::path& dir, const std::string& ext,
                                      std::vector<std::string>* warnings) {
  std::map<int, fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    long long id = 0;
    if (e.path().extension() != ext || !ParseInt(e.path().stem().string(), &id) || id < 0 ||
        id > 65534) {
      warnings->push_back(e.path().string() + ": ignored (expected <non-negative integer>" + ext +
                          ")");
      continue;
    }
    out[static_cast<int>(id)] = e.path();
  }
  return out;
}

}  // namespace

std::string LabelImageName(int frame) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.png", frame);
  return buf;
}

std::vector<FrameRow> ParseFramesCsv(const std::string& text, const std::string& source) {
  CsvLines csv(text, source);
  csv.ExpectHeader(kFramesHeader);
  std::vector<FrameRow> out;
  std::vector<std::string_view> f;
  std::string_view line;
  while (csv.Next(&line)) {
    csv.Split(line, 4, &f, true);
    FrameRow r;
    r.frame = csv.Count(f[0], "frame");
    r.timestamp = csv.Double(f[1], "timestamp");
    const std::string_view st = Trim(f[2]);
    if (st == "ok")
      r.status = FrameStatus::kOk;
    else if (st == "lost")
      r.status = FrameStatus::kLost;
    else if (st == "skipped")
      r.status = FrameStatus::kSkipped;
    else
      JR_FAIL(csv.Where(), ": column status: '", st, "' is not ok, lost or skipped");
    r.reason = std::string(Trim(f[3]));
    JR_CHECK(out.empty() || r.frame > out.back().frame, csv.Where(),
             ": frame indices must increase");
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<LabelRow> ParseLabelsCsv(const std::string& text, const std::string& source) {
  CsvLines csv(text, source);
  csv.ExpectHeader(kLabelsHeader);
  std::vector<LabelRow> out;
  out.reserve(text.size() / 40);
  std::vector<std::string_view> f;
  std::string_view line;
  while (csv.Next(&line)) {
    csv.Split(line, 8, &f);
    LabelRow r;
    r.frame = csv.Count(f[0], "frame");
    r.timestamp = csv.Double(f[1], "timestamp");
    const std::string_view kind = Trim(f[2]);
    if (kind == "point3d")
      r.is_3d = true;
    else if (kind != "point2d")
      JR_FAIL(csv.Where(), ": column kind: '", kind, "' is not point3d or point2d");
    r.u = static_cast<float>(csv.Double(f[3], "u"));
    r.v = static_cast<float>(csv.Double(f[4], "v"));
    r.depth_m = static_cast<float>(csv.Double(f[5], "depth_m"));
    JR_CHECK(r.depth_m >= 0.f, csv.Where(), ": column depth_m: negative depth");
    const long long seg = csv.Int(f[6], "segment");
    JR_CHECK(seg >= -1 && seg < (1LL << 31), csv.Where(), ": column segment: ", seg,
             " out of range");
    r.segment = static_cast<int>(seg);
    r.map = csv.MapId(f[7], "map");
    JR_CHECK(out.empty() || r.frame >= out.back().frame, csv.Where(),
             ": rows must be sorted by frame");
    out.push_back(r);
  }
  return out;
}

std::vector<MapStatsRow> ParseMapStatsCsv(const std::string& text, const std::string& source) {
  CsvLines csv(text, source);
  csv.ExpectHeader(kMapStatsHeader);
  std::vector<MapStatsRow> out;
  std::vector<std::string_view> f;
  std::string_view line;
  while (csv.Next(&line)) {
    csv.Split(line, 5, &f);
    MapStatsRow r;
    r.frame = csv.Count(f[0], "frame");
    r.map = csv.MapId(f[1], "map");
    JR_CHECK(r.map >= 0, csv.Where(), ": column map: must be >= 0");
    r.keyframes = csv.Count(f[2], "keyframes");
    r.point_landmarks = csv.Count(f[3], "point_landmarks");
    r.plane_landmarks = csv.Count(f[4], "plane_landmarks");
    out.push_back(r);
  }
  return out;
}

Timings ParseTimingsCsv(const std::string& text, const std::string& source) {
  CsvLines csv(text, source);
  const std::string header(csv.Header());
  std::vector<std::string> cols;
  size_t b = 0;
  while (true) {
    const size_t c = header.find(',', b);
    cols.emplace_back(Trim(
        std::string_view(header).substr(b, c == std::string::npos ? std::string::npos : c - b)));
    if (c == std::string::npos) break;
    b = c + 1;
  }
  JR_CHECK(cols.size() >= 2 && cols.front() == "frame" && cols.back() == "total", source,
           ":1: header must be 'frame,<stage>...,total', got '", header, "'");
  Timings t;
  t.stages.assign(cols.begin() + 1, cols.end() - 1);
  for (const auto& s : t.stages) JR_CHECK(!s.empty(), source, ":1: empty stage name");
  t.stage_ms.resize(t.stages.size());
  std::vector<std::string_view> f;
  std::string_view line;
  while (csv.Next(&line)) {
    csv.Split(line, cols.size(), &f);
    t.frame.push_back(csv.Count(f[0], "frame"));
    for (size_t s = 0; s < t.stages.size(); ++s) {
      const double ms = csv.Double(f[s + 1], cols[s + 1].c_str());
      JR_CHECK(ms >= 0.0, csv.Where(), ": column ", cols[s + 1], ": negative time");
      t.stage_ms[s].push_back(ms);
    }
    const double total = csv.Double(f.back(), "total");
    JR_CHECK(total >= 0.0, csv.Where(), ": column total: negative time");
    t.total_ms.push_back(total);
  }
  return t;
}

std::vector<LandmarkRow> ParseLandmarksCsv(const std::string& text, const std::string& source) {
  CsvLines csv(text, source);
  csv.ExpectHeader(kLandmarksHeader);
  std::vector<LandmarkRow> out;
  std::vector<std::string_view> f;
  std::string_view line;
  while (csv.Next(&line)) {
    csv.Split(line, 6, &f);
    LandmarkRow r;
    r.map = csv.MapId(f[0], "map");
    JR_CHECK(r.map >= 0, csv.Where(), ": column map: must be >= 0");
    r.landmark = csv.Int(f[1], "landmark");
    const std::string_view kind = Trim(f[2]);
    if (kind == "plane")
      r.is_plane = true;
    else if (kind != "point")
      JR_FAIL(csv.Where(), ": column kind: '", kind, "' is not point or plane");
    r.first_frame = csv.Count(f[3], "first_frame");
    r.u = csv.Double(f[4], "u");
    r.v = csv.Double(f[5], "v");
    out.push_back(r);
  }
  return out;
}

std::vector<int> RunFolder::MapIds() const {
  std::set<int> ids;
  if (camera) ids.insert(0);
  for (const auto& [id, _] : keyframes) ids.insert(id);
  for (const auto& [id, _] : objects) ids.insert(id);
  if (labels) {
    for (const auto& l : *labels) {
      if (l.map >= 0) ids.insert(l.map);
    }
  }
  if (map_stats) {
    for (const auto& r : *map_stats) ids.insert(r.map);
  }
  if (landmarks) {
    for (const auto& r : *landmarks) ids.insert(r.map);
  }
  return {ids.begin(), ids.end()};
}

RunFolder LoadRunFolder(const fs::path& dir) {
  std::error_code ec;
  JR_CHECK(fs::is_directory(dir, ec), dir.string(),
           ": run folder does not exist or is not a folder");
  RunFolder run;
  run.dir = dir;
  if (auto t = ReadIfExists(dir / "config.json"))
    run.config = ParseJsonText(*t, (dir / "config.json").string());
  if (auto t = ReadIfExists(dir / "runtime.json"))
    run.runtime = ParseJsonText(*t, (dir / "runtime.json").string());
  if (auto t = ReadIfExists(dir / "frames.csv"))
    run.frames = ParseFramesCsv(*t, (dir / "frames.csv").string());
  if (fs::exists(dir / "camera.txt", ec)) run.camera = ReadTumTrajectory(dir / "camera.txt");
  for (const auto& [id, p] : NumberedFiles(dir / "keyframes", ".txt", &run.warnings)) {
    run.keyframes[id] = ReadTumTrajectory(p);
  }
  for (const auto& [id, p] : NumberedFiles(dir / "objects", ".txt", &run.warnings)) {
    JR_CHECK(id > 0, p.string(), ": object maps are numbered from 1 (map 0 is camera.txt)");
    run.objects[id] = ReadTumTrajectory(p);
  }
  for (const auto& [id, p] : NumberedFiles(dir / "objects_history", ".txt", &run.warnings)) {
    JR_CHECK(id > 0, p.string(), ": object maps are numbered from 1");
    run.object_histories[id] = ReadTumTrajectory(p);
  }
  if (auto t = ReadIfExists(dir / "labels.csv"))
    run.labels = ParseLabelsCsv(*t, (dir / "labels.csv").string());
  run.label_images = NumberedFiles(dir / "labels", ".png", &run.warnings);
  if (auto t = ReadIfExists(dir / "map_stats.csv"))
    run.map_stats = ParseMapStatsCsv(*t, (dir / "map_stats.csv").string());
  if (auto t = ReadIfExists(dir / "timings.csv"))
    run.timings = ParseTimingsCsv(*t, (dir / "timings.csv").string());
  if (auto t = ReadIfExists(dir / "landmarks.csv"))
    run.landmarks = ParseLandmarksCsv(*t, (dir / "landmarks.csv").string());
  JR_CHECK(run.camera || !run.objects.empty() || run.labels || !run.label_images.empty(),
           dir.string(),
           ": not a run folder (none of camera.txt, objects/<map>.txt, labels.csv, labels/*.png)");
  return run;
}

}  // namespace jr::eval
