#include "core/host_probe.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace jr {
namespace {

TEST(HostProbe, TimesTheWorkloadAndRejectsNoRepeats) {
  for (int threads : {1, 2}) {
    const double ms = HostProbeMs(3, threads);
    EXPECT_TRUE(std::isfinite(ms));
    EXPECT_GT(ms, 0.0);
  }
  EXPECT_GE(HostProbeThreads(), 1);
  EXPECT_THROW(HostProbeMs(0, 1), Error);
  EXPECT_THROW(HostProbeMs(1, 0), Error);
}

}  // namespace
}  // namespace jr
