#include "eval/report/common.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/strings.h"
#include "io/image.h"

namespace jr::report {

#include "plot_script.inc"

namespace fs = std::filesystem;

std::array<uint8_t, 3> MapColor(int map_id) {
  static constexpr std::array<std::array<uint8_t, 3>, 8> kPalette = {{{31, 119, 180},
                                                                      {255, 127, 14},
                                                                      {44, 160, 44},
                                                                      {214, 39, 40},
                                                                      {148, 103, 189},
                                                                      {140, 86, 75},
                                                                      {227, 119, 194},
                                                                      {188, 189, 34}}};
  if (map_id < 0) return {150, 150, 150};
  if (map_id == 0) return {90, 120, 160};
  return kPalette[static_cast<size_t>(map_id - 1) % kPalette.size()];
}

std::string MapColorHex(int map_id) {
  const auto c = MapColor(map_id);
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buf;
}

std::string HtmlEscape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string WritePng(const fs::path& out_dir, const std::string& rel, const cv::Mat& image) {
  const fs::path p = out_dir / rel;
  fs::create_directories(p.parent_path());
  WriteImage(p, image, {cv::IMWRITE_PNG_COMPRESSION, 3});
  return rel;
}

std::string FormatNumber(const Json& v, int digits) {
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (!v.is_number()) return v.is_string() ? v.get<std::string>() : "&ndash;";
  const double d = v.get<double>();
  if (!std::isfinite(d)) return "&ndash;";
  std::ostringstream os;
  os.precision(digits);
  os << d;
  return os.str();
}

void ChartSet::Line(const std::string& rel_png, const std::string& title, const std::string& xlabel,
                    const std::string& ylabel, const Json& series, bool log_y) {
  charts_.push_back({{"type", "line"},
                     {"out", rel_png},
                     {"title", title},
                     {"xlabel", xlabel},
                     {"ylabel", ylabel},
                     {"series", series},
                     {"log_y", log_y}});
}

void ChartSet::Box(const std::string& rel_png, const std::string& title, const std::string& ylabel,
                   const Json& groups) {
  charts_.push_back({{"type", "box"},
                     {"out", rel_png},
                     {"title", title},
                     {"ylabel", ylabel},
                     {"groups", groups}});
}

void ChartSet::Bar(const std::string& rel_png, const std::string& title, const std::string& ylabel,
                   const Json& bars) {
  charts_.push_back(
      {{"type", "bar"}, {"out", rel_png}, {"title", title}, {"ylabel", ylabel}, {"bars", bars}});
}

std::vector<std::string> ChartSet::Draw(const fs::path& out_dir, const std::string& python,
                                        std::string* why) const {
  std::vector<std::string> drawn;
  if (charts_.empty()) return drawn;
  const fs::path dir = out_dir / "charts";
  fs::create_directories(dir);
  WriteFileAtomic(dir / "spec.json", charts_.dump(1));
  WriteFileAtomic(dir / "plot.py", kPlotScript);
  if (!fs::exists(python)) {
    *why = python + " not found (install python3-matplotlib); chart data: charts/spec.json";
    return drawn;
  }
  // Paths are ours (no quotes inside), so plain single quoting is safe.
  const std::string cmd = "'" + python + "' '" + (dir / "plot.py").string() + "' '" +
                          (dir / "spec.json").string() + "' '" + out_dir.string() + "' 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) {
    *why = "cannot start " + python;
    return drawn;
  }
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  std::istringstream lines(out);
  std::string line, failures;
  while (std::getline(lines, line)) {
    if (line.rfind("ok ", 0) == 0) {
      drawn.push_back(line.substr(3));
    } else if (line.rfind("fail ", 0) == 0) {
      failures += line.substr(5) + "; ";
    }
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 2) {
    *why = "matplotlib is not available to " + python +
           " (apt-get install python3-matplotlib); chart data: charts/spec.json";
  } else if (status != 0) {
    *why = "the chart script failed: " + out.substr(0, 400);
  } else if (!failures.empty()) {
    *why = "some charts had no data: " + failures;
  }
  return drawn;
}

}  // namespace jr::report
