#include "core/host_probe.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/timer.h"

namespace jr {
namespace {

struct ProbeData {
  std::vector<float> a, b;
  std::vector<std::uint32_t> keys;
  std::vector<double> m;
  ProbeData() : a(1 << 20), b(1 << 20), keys(200000), m(96 * 96) {
    for (size_t i = 0; i < a.size(); ++i) a[i] = static_cast<float>(i % 97);
    for (size_t i = 0; i < m.size(); ++i) m[i] = static_cast<double>(i % 13) * 0.01;
  }
};

// One run of the workload; returns a value that depends on all of it, so none is optimised away.
double RunOnce(ProbeData* d) {
  std::uint32_t s = 12345u;  // a fixed linear congruential sequence: the same keys every run
  for (auto& k : d->keys) {
    s = s * 1664525u + 1013904223u;
    k = s;
  }
  std::sort(d->keys.begin(), d->keys.end());
  for (int pass = 0; pass < 4; ++pass) {
    const std::vector<float>& a = d->a;
    std::vector<float>& b = d->b;
    for (size_t i = 2; i + 2 < a.size(); ++i) {
      b[i] = 0.1f * a[i - 2] + 0.2f * a[i - 1] + 0.4f * a[i] + 0.2f * a[i + 1] + 0.1f * a[i + 2];
    }
    std::swap(d->a, d->b);
  }
  const int n = 96;
  double acc = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      double t = 0.0;
      for (int k = 0; k < n; ++k) {
        t += d->m[static_cast<size_t>(i * n + k)] * d->m[static_cast<size_t>(k * n + j)];
      }
      acc += t;
    }
  }
  return acc + d->a[d->a.size() / 2] + d->keys[d->keys.size() / 2];
}

}  // namespace

double HostProbeMs(int repeats, int threads) {
  JR_CHECK(repeats >= 1, "HostProbeMs: repeats must be >= 1, got ", repeats);
  JR_CHECK(threads >= 1, "HostProbeMs: threads must be >= 1, got ", threads);
  std::vector<ProbeData> data(static_cast<size_t>(threads));
  std::vector<double> sums(static_cast<size_t>(threads), 0.0);
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r) {
    Timer t;
    std::vector<std::thread> workers;
    for (int k = 1; k < threads; ++k) {
      workers.emplace_back(
          [&, k] { sums[static_cast<size_t>(k)] += RunOnce(&data[static_cast<size_t>(k)]); });
    }
    sums[0] += RunOnce(&data[0]);
    for (auto& w : workers) w.join();
    ms.push_back(t.ElapsedMs());
  }
  volatile double sink = 0.0;
  for (double s : sums) sink = sink + s;
  std::sort(ms.begin(), ms.end());
  const size_t k = ms.size();
  return k % 2 ? ms[k / 2] : 0.5 * (ms[k / 2 - 1] + ms[k / 2]);
}

int HostProbeThreads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(std::min(n, 8u));
}

double HostProbeDefaultMs() { return HostProbeMs(5, HostProbeThreads()); }

HostCpuTicks ReadHostCpuTicks() {
  HostCpuTicks t;
  std::ifstream in("/proc/stat");
  std::string line;
  if (!in || !std::getline(in, line) || line.rfind("cpu ", 0) != 0) return t;
  std::istringstream fields(line.substr(4));
  // user nice system idle iowait irq softirq steal (guest times are already in user and nice)
  unsigned long long v[8] = {};
  for (int i = 0; i < 8; ++i) {
    if (!(fields >> v[i])) return HostCpuTicks{};
  }
  for (unsigned long long x : v) t.total += x;
  t.steal = v[7];
  return t;
}

double StealPercent(const HostCpuTicks& before, const HostCpuTicks& after) {
  if (after.total <= before.total || after.steal < before.steal) return -1.0;
  return 100.0 * static_cast<double>(after.steal - before.steal) /
         static_cast<double>(after.total - before.total);
}

}  // namespace jr
