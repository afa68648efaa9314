#include "batch/fake_run.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include "io/json.h"
#include "support/run_from_gt.h"

namespace jr::test {
namespace fs = std::filesystem;

std::string FakeDefaultConfig() {
  return R"({"registration": {"inlier_ratio": 0.4, "min_matches": 10},
             "detection": {"outlier_ratio": 0.5, "mode": "segments"},
             "fake": {"sleep_ms": 0}})";
}

int FakeRunMain(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--print-config") {
    std::printf("%s\n", Json::parse(FakeDefaultConfig()).dump(2).c_str());
    return 0;
  }
  std::string seq, out, config;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--config" && i + 1 < argc) {
      config = argv[++i];
    } else if (a == "--seed" && i + 1 < argc) {
      ++i;
    } else if (seq.empty() && a.rfind("--", 0) != 0) {
      seq = a;
    } else {
      std::fprintf(stderr, "fake run: unexpected argument %s\n", a.c_str());
      return 2;
    }
  }
  if (seq.empty() || out.empty() || config.empty()) {
    std::fprintf(stderr, "fake run: usage SEQ --out RUN --config C [--seed S]\n");
    return 2;
  }
  const Json c = LoadJsonFile(config);
  const int sleep_ms = c["fake"]["sleep_ms"].get<int>();
  if (sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms));
  if (fs::exists(fs::path(seq) / kAbortMarker)) {
    std::fprintf(stderr, "fake pipeline: assertion failed on %s, aborting\n", seq.c_str());
    std::fflush(stderr);
    std::abort();
  }
  WriteRunFromGroundTruth(seq, out);
  std::printf("fake run: wrote %s\n", out.c_str());
  return 0;
}

}  // namespace jr::test
