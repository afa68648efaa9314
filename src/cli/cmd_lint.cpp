#include <cstdio>

#include "cli/args.h"
#include "core/error.h"
#include "scene/scene.h"
#include "scene/scene_check.h"

namespace jr::cli {

const char* CmdLintSummary() {
  return "check scene files for motion no real scene can have (objects passing through solids)";
}

int CmdLint(int argc, char** argv) {
  ArgParser p("lint", "SCENE.json... [--tolerance-mm T] [--spacing-mm S]",
              "Loads each scene (every format error names the file and field) and tests, at every "
              "frame, each\nobject against every static solid and every other object: a sample "
              "point of one solid deeper\nthan the tolerance inside a box, cylinder or sphere is "
              "an interpenetration. Meshes are sampled\nat their vertices and have no inside "
              "test, so mesh-against-mesh pairs are counted as unchecked.\nExit status 1 if any "
              "scene has an interpenetration.");
  p.Positional("SCENE.json", "scene description (several may be given)", true, true);
  p.Option("tolerance-mm", "T", "depth inside a solid that counts (default 5)");
  p.Option("spacing-mm", "S", "grid spacing of a primitive's volume samples (default 10)");
  if (!p.Parse(argc, argv)) return 0;
  SceneCheckOptions opt;
  opt.tolerance_m = p.GetDouble("tolerance-mm", 5.0) / 1000.0;
  opt.sample_spacing_m = p.GetDouble("spacing-mm", 10.0) / 1000.0;
  if (!(opt.tolerance_m > 0.0)) throw UsageError("lint: --tolerance-mm must be > 0");
  if (!(opt.sample_spacing_m >= 0.001)) throw UsageError("lint: --spacing-mm must be >= 1");
  int bad = 0;
  for (const std::string& file : p.positionals()) {
    const Scene scene = LoadScene(file);
    const SceneCheckResult r = CheckInterpenetration(scene, opt);
    std::printf("%s: %zu interpenetrating pair(s); %d pairs checked over %d frames, %d unchecked\n",
                file.c_str(), r.overlaps.size(), r.pairs_checked, scene.frames, r.pairs_unchecked);
    for (const Interpenetration& o : r.overlaps) {
      std::printf("  %s inside %s: frames %d-%d (%d frames), deepest %.1f mm at frame %d\n",
                  o.a.c_str(), o.b.c_str(), o.first_frame, o.last_frame, o.frames,
                  1000.0 * o.max_depth_m, o.worst_frame);
    }
    bad += !r.overlaps.empty();
  }
  return bad > 0 ? 1 : 0;
}

}  // namespace jr::cli
