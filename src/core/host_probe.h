#pragma once
// A fixed CPU workload whose time says how fast this host is right now, so that run times
// measured at different moments (a nightly against its baseline) can be compared on a host whose
// speed swings by 1.4-2x (docs/batch.md, "Host speed"). It does not call any jointrecon code: a
// slower pipeline must not slow the probe down with it.
namespace jr {

// Bump when the workload changes: probe times of two versions are not comparable.
constexpr int kHostProbeVersion = 1;

// Median wall time in ms of `repeats` (>= 1) runs of the workload, each run on `threads` (>= 1)
// threads at once (the calling thread and threads - 1 more; one copy of the workload each, about
// 14 ms on the 2-core VM of results/perf/provenance.txt): a 4 MB five-tap filter (memory
// streaming), a sort of 200k keys (branches) and a 96x96 matrix product (floating point). With
// as many threads as the host has cores it sees what a parallel pipeline sees: with one thread,
// two other busy threads on a 2-core host were often both put on the other core and the probe
// did not slow down while the pipeline ran at half speed.
double HostProbeMs(int repeats, int threads);

// The probe's default thread count: the host's hardware threads (1 when unknown, at most 8).
int HostProbeThreads();

// The probe as `jointrecon run` and bench_pipeline take it, before and after their frames:
// HostProbeMs(5, HostProbeThreads()), about 70 ms on that VM.
double HostProbeDefaultMs();

// The host's CPU time so far, all cores, in clock ticks (Linux /proc/stat, first line): the total
// and the part a hypervisor gave to other guests ("steal"). Zeros where it cannot be read.
struct HostCpuTicks {
  unsigned long long total = 0, steal = 0;
};
HostCpuTicks ReadHostCpuTicks();
// Percent of the host's CPU time between two readings that was stolen; -1 when unknown (no
// /proc/stat, or no time passed). A diagnostic next to the probe: a slow phase of the host that
// the probe does not see may show up here (docs/batch.md, "Host speed").
double StealPercent(const HostCpuTicks& before, const HostCpuTicks& after);

}  // namespace jr
