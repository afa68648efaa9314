#pragma once
// The benchmarks' main: the allocator tuning of the CLI (core/alloc.h) first, so a benchmark
// measures what `jointrecon run` runs, then Google Benchmark's own main. The context line
// "malloc_tuning" in the JSON says whether it applied (JR_MALLOC_TUNING=0 turns it off).
#include <benchmark/benchmark.h>

#include "core/alloc.h"

#define JR_BENCHMARK_MAIN()                                             \
  int main(int argc, char** argv) {                                     \
    const bool tuned = jr::TuneAllocatorForFrames();                    \
    benchmark::Initialize(&argc, argv);                                 \
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;   \
    benchmark::AddCustomContext("malloc_tuning", tuned ? "on" : "off"); \
    benchmark::RunSpecifiedBenchmarks();                                \
    benchmark::Shutdown();                                              \
    return 0;                                                           \
  }
