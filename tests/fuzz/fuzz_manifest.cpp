// The batch manifest loader (eval/batch/manifest.h): any bytes as a manifest in a scratch folder
// that holds two empty sequence folders and a scene file, so that relative paths can resolve.
#include "eval/batch/manifest.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path dir = jr::fuzz::Scratch() / "manifest";
  static const bool made = [&] {
    std::filesystem::create_directories(dir / "seqA");
    std::filesystem::create_directories(dir / "seqB");
    std::ofstream(dir / "scene.json") << "{}";
    std::ofstream(dir / "config.json") << "{\"ba\": {\"mode\": \"sync\"}}";
    return true;
  }();
  (void)made;
  const std::filesystem::path file = dir / "m.json";
  jr::fuzz::WriteBytes(file, data, size);
  jr::fuzz::ExpectOnlyJrErrors([&] {
    const jr::batch::Manifest m = jr::batch::LoadManifest(file);
    for (const auto& g : jr::batch::ExpandGrid(m)) (void)jr::batch::FormatOverrides(g);
  });
  return 0;
}
