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

TEST(HostProbe, StealPercentIsTheStolenShareOfTheTicksBetweenTwoReadings) {
  EXPECT_DOUBLE_EQ(StealPercent({100, 10}, {300, 30}), 10.0);
  EXPECT_DOUBLE_EQ(StealPercent({100, 10}, {300, 10}), 0.0);
  EXPECT_EQ(StealPercent({100, 10}, {100, 10}), -1.0) << "no time passed";
  EXPECT_EQ(StealPercent({300, 30}, {100, 10}), -1.0) << "readings in the wrong order";
  EXPECT_EQ(StealPercent({}, {}), -1.0) << "unreadable /proc/stat";
#ifdef __linux__
  const HostCpuTicks a = ReadHostCpuTicks();
  EXPECT_GT(a.total, 0u);
  EXPECT_LE(a.steal, a.total);
  HostProbeMs(2, 1);  // some CPU time between the readings
  const HostCpuTicks b = ReadHostCpuTicks();
  EXPECT_GE(b.total, a.total);
  EXPECT_GE(b.steal, a.steal);
#endif
}

}  // namespace
}  // namespace jr
