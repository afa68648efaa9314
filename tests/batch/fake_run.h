#pragma once
// A stand-in for `jointrecon run` used through JR_BATCH_RUN_COMMAND: test_batch re-invokes itself
// as "test_batch --fake-run ARGS". It writes the run folder from the sequence's ground truth
// (tests/support/run_from_gt.h), so the batch machinery is tested without the pipeline, and
// injects faults on request: a sequence holding a file ABORT_PIPELINE makes it abort(), config
// "fake.sleep_ms" makes it sleep first (timeouts, killing a batch mid-run).
#include <string>

namespace jr::test {

inline constexpr const char* kFakeRunFlag = "--fake-run";
inline constexpr const char* kAbortMarker = "ABORT_PIPELINE";

// The default config the fake prints for --print-config.
std::string FakeDefaultConfig();

// argv after "--fake-run": "SEQ --print-config" or "SEQ --out RUN --config C [--seed S]".
int FakeRunMain(int argc, char** argv);

}  // namespace jr::test
