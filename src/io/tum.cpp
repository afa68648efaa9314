#include "io/tum.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/strings.h"

namespace jr {
namespace {

// Calls fn(tokens, line_number) for every data line; handles comments and leading header lines.
template <typename Fn>
void ForEachDataLine(const std::string& text, const std::string& source, Fn fn) {
  std::istringstream in(text);
  std::string line;
  size_t lineno = 0;
  bool seen_data = false;
  while (std::getline(in, line)) {
    ++lineno;
    std::string_view s = Trim(line);
    if (s.empty() || s[0] == '#') continue;
    auto tok = SplitWhitespace(s);
    double t;
    if (!ParseDouble(tok[0], &t)) {
      JR_CHECK(!seen_data, source, ":", lineno, ": malformed line (expected a timestamp first): '",
               std::string(s.substr(0, 80)), "'");
      continue;  // a header line without '#'
    }
    seen_data = true;
    fn(tok, t, lineno);
  }
}

}  // namespace

std::vector<TumListEntry> ParseTumList(const std::string& text, const std::string& source) {
  std::vector<TumListEntry> out;
  ForEachDataLine(text, source, [&](const std::vector<std::string_view>& tok, double t, size_t ln) {
    JR_CHECK(tok.size() == 2, source, ":", ln, ": expected 'timestamp path', got ", tok.size(),
             " fields");
    JR_CHECK(out.empty() || t > out.back().timestamp, source, ":", ln,
             ": timestamps must increase strictly");
    out.push_back({t, std::string(tok[1])});
  });
  return out;
}

std::vector<TumListEntry> ReadTumList(const std::filesystem::path& file) {
  return ParseTumList(ReadFileToString(file), file.string());
}

std::vector<StampedPose> ParseTumTrajectory(const std::string& text, const std::string& source) {
  std::vector<StampedPose> out;
  ForEachDataLine(text, source, [&](const std::vector<std::string_view>& tok, double t, size_t ln) {
    JR_CHECK(tok.size() == 8, source, ":", ln, ": expected 8 fields 't tx ty tz qx qy qz qw', got ",
             tok.size());
    double v[7];
    for (int k = 0; k < 7; ++k) {
      JR_CHECK(ParseDouble(tok[k + 1], &v[k]), source, ":", ln, ": field ", k + 2,
               " is not a finite number: '", std::string(tok[k + 1]), "'");
    }
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    const double n = q.norm();
    JR_CHECK(std::abs(n - 1.0) < 1e-2, source, ":", ln, ": quaternion norm ", n,
             " is not 1 (expected qx qy qz qw of a rotation)");
    JR_CHECK(out.empty() || t > out.back().timestamp, source, ":", ln,
             ": timestamps must increase strictly");
    out.push_back({t, Rigid3(q, Eigen::Vector3d(v[0], v[1], v[2]))});
  });
  return out;
}

std::vector<StampedPose> ReadTumTrajectory(const std::filesystem::path& file) {
  return ParseTumTrajectory(ReadFileToString(file), file.string());
}

std::string FormatTimestamp(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

std::string FormatTumList(const std::vector<TumListEntry>& entries, const std::string& header) {
  std::string s = "# " + header + "\n# timestamp filename\n";
  for (const auto& e : entries) s += FormatTimestamp(e.timestamp) + " " + e.path + "\n";
  return s;
}

std::string FormatTumTrajectory(const std::vector<StampedPose>& poses, const std::string& header) {
  std::string s = "# " + header + "\n# timestamp tx ty tz qx qy qz qw\n";
  char buf[256];
  for (const auto& p : poses) {
    Eigen::Quaterniond q = p.pose.rotation.normalized();
    if (q.w() < 0) q.coeffs() *= -1.0;  // canonical sign, for byte-stable files
    const Eigen::Vector3d& t = p.pose.translation;
    std::snprintf(buf, sizeof buf, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                  FormatTimestamp(p.timestamp).c_str(), t.x(), t.y(), t.z(), q.x(), q.y(), q.z(),
                  q.w());
    s += buf;
  }
  return s;
}

std::vector<std::pair<size_t, size_t>> AssociateTimestamps(const std::vector<double>& a,
                                                           const std::vector<double>& b,
                                                           double max_dt) {
  struct Cand {
    double diff;
    size_t i, j;
  };
  std::vector<Cand> cands;
  size_t lo = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    while (lo < b.size() && b[lo] < a[i] - max_dt) ++lo;
    for (size_t j = lo; j < b.size() && b[j] <= a[i] + max_dt; ++j) {
      cands.push_back({std::abs(a[i] - b[j]), i, j});
    }
  }
  std::stable_sort(cands.begin(), cands.end(),
                   [](const Cand& x, const Cand& y) { return x.diff < y.diff; });
  std::vector<char> used_a(a.size(), 0), used_b(b.size(), 0);
  std::vector<std::pair<size_t, size_t>> out;
  for (const auto& c : cands) {
    if (used_a[c.i] || used_b[c.j]) continue;
    used_a[c.i] = used_b[c.j] = 1;
    out.emplace_back(c.i, c.j);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<Rigid3> InterpolatePose(const std::vector<StampedPose>& traj, double t,
                                      double max_gap) {
  if (traj.empty() || t < traj.front().timestamp || t > traj.back().timestamp) return std::nullopt;
  auto it = std::lower_bound(traj.begin(), traj.end(), t,
                             [](const StampedPose& p, double x) { return p.timestamp < x; });
  if (it->timestamp == t) return it->pose;
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  if (b.timestamp - a.timestamp > max_gap) return std::nullopt;
  return Interpolate(a.pose, b.pose, (t - a.timestamp) / (b.timestamp - a.timestamp));
}

}  // namespace jr
