// The scene JSON loader (scene/scene.h ParseScene): any bytes as a scene description, named as
// if it were a file in the shipped scenes/ folder so that its asset paths (textures, meshes)
// resolve like those of the seeds. Nothing is written there.
#include "fuzz_common.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file =
      std::filesystem::path(JR_SOURCE_DIR) / "scenes" / "fuzz_input.json";
  jr::fuzz::ExpectOnlyJrErrors([&] {
    const jr::Scene s = jr::ParseScene(jr::fuzz::Text(data, size), file);
    for (const auto& o : s.objects) (void)jr::FirstMovingFrame(o, 30);
  });
  return 0;
}
