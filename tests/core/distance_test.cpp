#include "core/distance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"

namespace jr {
namespace {

// Every length that exercises a different tail of the vector loops (32-wide blocks, 8-wide
// blocks, single elements), against a double-precision sum.
TEST(SquaredL2, MatchesADoubleSumForEveryTailLength) {
  Rng rng(7);
  for (int n : {0, 1, 3, 4, 7, 8, 9, 31, 32, 33, 40, 64, 127, 128, 129, 256}) {
    std::vector<float> a(static_cast<size_t>(n)), b(static_cast<size_t>(n));
    double ref = 0.0;
    for (int i = 0; i < n; ++i) {
      a[static_cast<size_t>(i)] = static_cast<float>(rng.Uniform(-1.0, 1.0));
      b[static_cast<size_t>(i)] = static_cast<float>(rng.Uniform(-1.0, 1.0));
      const double d = static_cast<double>(a[static_cast<size_t>(i)]) - b[static_cast<size_t>(i)];
      ref += d * d;
    }
    const float got = SquaredL2(a.data(), b.data(), n);
    EXPECT_NEAR(got, ref, 1e-5 * (1.0 + ref)) << "n = " << n;
    EXPECT_EQ(SquaredL2(a.data(), a.data(), n), 0.f) << "n = " << n;
  }
}

}  // namespace
}  // namespace jr
