#pragma once
// Closed-form alignment of corresponding point sets (Umeyama 1991; Horn 1987 for the rigid case).
#include <Eigen/Core>
#include <vector>

#include "geometry/rigid3.h"

namespace jr {

struct Alignment {
  bool success = false;
  Rigid3 b_from_a;     // rotation and translation
  double scale = 1.0;  // 1 unless with_scale
};

// Finds b_from_a (and scale if with_scale) minimising sum |b_i - (s R a_i + t)|^2.
// Needs at least 3 non-collinear pairs for a unique rotation; fewer gives success = false.
Alignment AlignUmeyama(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                       bool with_scale);

}  // namespace jr
