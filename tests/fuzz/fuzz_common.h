#pragma once
// Shared by the libFuzzer targets (tests/fuzz/README.md): a per-process scratch folder and the
// rule every target checks. Bad input must end in jr::Error (a clear message naming the file or
// field); a crash, a sanitizer report, a hang or any other exception is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace jr::fuzz {

inline const std::filesystem::path& Scratch() {
  static const std::filesystem::path dir = [] {
    const char* t = std::getenv("TMPDIR");
    std::filesystem::path d =
        std::filesystem::path(t && *t ? t : "/tmp") / ("jr_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void WriteBytes(const std::filesystem::path& p, const uint8_t* data, size_t size) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs f; jr::Error is the expected outcome of bad input, anything else aborts (a finding).
template <class F>
void ExpectOnlyJrErrors(F&& f) {
  try {
    f();
  } catch (const jr::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: exception other than jr::Error escaped: %s\n", e.what());
    std::abort();
  }
}

}  // namespace jr::fuzz
