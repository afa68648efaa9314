// Keeps the layers honest (docs/architecture.md): every #include "<module>/..." in a module's
// sources must name the module itself or one it may use. A new edge is a design decision: change
// the table here and the graph in docs/architecture.md together.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>

#include "support/test_util.h"

namespace jr {
namespace {

const std::map<std::string, std::set<std::string>>& AllowedDeps() {
  static const std::map<std::string, std::set<std::string>> kAllowed = {
      {"core", {}},
      {"geometry", {"core"}},
      {"io", {"core", "geometry"}},
      {"scene", {"core", "geometry", "io"}},
      {"render", {"core", "geometry", "io", "scene"}},
      {"frontend", {"core", "geometry"}},
      {"registration", {"core", "geometry", "frontend"}},
      {"mapping", {"core", "geometry", "frontend", "registration"}},
      {"pipeline", {"core", "geometry", "io", "frontend", "registration", "mapping"}},
      {"eval", {"core", "geometry", "io", "frontend", "render", "scene"}},
      {"batch", {"core", "geometry", "io", "eval"}},
  };
  return kAllowed;
}

void CheckFolder(const std::string& module, const test::fs::path& dir, int* files) {
  const auto& allowed = AllowedDeps().at(module);
  const std::regex inc(R"re(^\s*#\s*include\s+"([a-z_]+)/)re");
  for (const auto& e : test::fs::recursive_directory_iterator(dir)) {
    const auto ext = e.path().extension();
    if (ext != ".h" && ext != ".cpp") continue;
    // eval/batch is its own module inside eval/.
    if (module == "eval" && e.path().string().find("/eval/batch/") != std::string::npos) continue;
    ++*files;
    std::ifstream in(e.path());
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      std::smatch m;
      if (!std::regex_search(line, m, inc)) continue;
      std::string dep = m[1];
      if (dep == "eval" && module == "batch") continue;
      if (dep == module || (module == "batch" && dep == "eval")) continue;
      if (module == "eval" && dep == "eval") continue;
      EXPECT_TRUE(allowed.count(dep)) << e.path() << ":" << lineno << ": module '" << module
                                      << "' may not include '" << dep << "/' (" << line << ")";
    }
  }
}

TEST(Layering, ModulesIncludeOnlyTheLayersBelowThem) {
  const auto root = test::SourceDir();
  int files = 0;
  for (const auto& [module, deps] : AllowedDeps()) {
    test::fs::path dir = module == "eval"    ? root / "eval"
                         : module == "batch" ? root / "eval" / "batch"
                                             : root / "src" / module;
    if (!test::fs::exists(dir)) continue;
    CheckFolder(module, dir, &files);
  }
  EXPECT_GT(files, 20);
}

}  // namespace
}  // namespace jr
