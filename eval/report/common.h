#pragma once
// Internal helpers shared by the report parts (not part of the public API).
#include <array>
#include <cstdint>
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "io/json.h"

namespace jr::report {

// Per-map colour (RGB): map 0 grey-blue, objects from a qualitative palette; -1 grey.
std::array<uint8_t, 3> MapColor(int map_id);
std::string MapColorHex(int map_id);
std::string HtmlEscape(const std::string& s);
// Writes a PNG (BGR or grey) and returns its path relative to the report folder.
std::string WritePng(const std::filesystem::path& out_dir, const std::string& rel,
                     const cv::Mat& image);
// Number with a few significant digits, or "–" for null/non-numbers.
std::string FormatNumber(const Json& v, int digits = 4);

// Line/box/bar charts described as JSON and drawn by scripts/plot.py (embedded in the binary) in
// one Python process. The spec is kept as DIR/charts/spec.json so a user can redraw the charts.
class ChartSet {
 public:
  // series: [{"label": ..., "x": [...], "y": [...]}]
  void Line(const std::string& rel_png, const std::string& title, const std::string& xlabel,
            const std::string& ylabel, const Json& series, bool log_y = false);
  // groups: [{"label": ..., "values": [...]}]
  void Box(const std::string& rel_png, const std::string& title, const std::string& ylabel,
           const Json& groups);
  // bars: [{"label": ..., "value": ...}]
  void Bar(const std::string& rel_png, const std::string& title, const std::string& ylabel,
           const Json& bars);
  bool empty() const { return charts_.empty(); }
  // Draws every chart; returns the relative paths drawn. On failure (no Python, no matplotlib)
  // returns none and sets *why.
  std::vector<std::string> Draw(const std::filesystem::path& out_dir, const std::string& python,
                                std::string* why) const;

 private:
  Json charts_ = Json::array();
};

}  // namespace jr::report
