// libFuzzer entry point of harness_sequence.h (also replayed by tests/io/fuzz_regression_test.cpp).
#include "harness_sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return jr::fuzz::FuzzSequenceOne(data, size);
}
