#pragma once
// The TUM list and trajectory parsers (io/tum.h) on the same bytes, then the association and
// interpolation that consume their output.
#include <algorithm>
#include <cmath>

#include "fuzz_common.h"
#include "io/tum.h"

namespace jr::fuzz {
// One input; returns normally unless it found a bug (then it aborts).
inline int FuzzTumOne(const uint8_t* data, size_t size) {
  const std::string text = jr::fuzz::Text(data, size);
  std::vector<double> stamps;
  jr::fuzz::ExpectOnlyJrErrors([&] {
    for (const auto& e : jr::ParseTumList(text, "fuzz/rgb.txt")) stamps.push_back(e.timestamp);
  });
  jr::fuzz::ExpectOnlyJrErrors([&] {
    const auto traj = jr::ParseTumTrajectory(text, "fuzz/groundtruth.txt");
    std::vector<double> t;
    for (const auto& p : traj) t.push_back(p.timestamp);
    std::sort(stamps.begin(), stamps.end());  // the association wants sorted lists
    std::sort(t.begin(), t.end());
    (void)jr::AssociateTimestamps(stamps, t, 0.02);
    for (double s : stamps) (void)jr::InterpolatePose(traj, s, 0.1);
    (void)jr::ParseTumTrajectory(jr::FormatTumTrajectory(traj, "# roundtrip"), "roundtrip");
  });
  return 0;
}

}  // namespace jr::fuzz
