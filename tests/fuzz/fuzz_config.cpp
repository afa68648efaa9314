// The pipeline config loader and the --set override parser (pipeline/config.h): the first byte
// chooses the mode. 0: the rest is a config file. 1: the rest is a list of --set assignments,
// one per line. 2: the first line is a config file, the other lines --set assignments.
#include <sstream>
#include <vector>

#include "fuzz_common.h"
#include "pipeline/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int mode = data[0] % 3;
  std::string rest = jr::fuzz::Text(data + 1, size - 1);
  const std::filesystem::path file = jr::fuzz::Scratch() / "config.json";
  std::vector<std::string> sets;
  std::string config_text;
  if (mode == 0) {
    config_text = rest;
  } else {
    std::istringstream in(rest);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (mode == 2 && first) {
        config_text = line;
      } else {
        sets.push_back(line);
      }
      first = false;
    }
  }
  if (mode != 1) {
    jr::fuzz::WriteBytes(file, reinterpret_cast<const uint8_t*>(config_text.data()),
                         config_text.size());
  }
  jr::fuzz::ExpectOnlyJrErrors([&] {
    const jr::ResolvedConfig rc = jr::ResolvePipelineConfig(mode == 1 ? "" : file.string(), sets);
    // A resolved config must survive its own round trip (what config.json of a run holds).
    const jr::PipelineOptions again = jr::PipelineOptionsFromJson(rc.json, "roundtrip");
    if (jr::PipelineOptionsToJson(again) != rc.json) {
      std::fprintf(stderr, "finding: resolved config does not round-trip\n");
      std::abort();
    }
  });
  return 0;
}
