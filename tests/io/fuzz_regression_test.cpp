// Replays the fuzz inputs in the normal build (docs/reliability.md): every seed of
// tests/fuzz/corpus/<target>/ and every input a fuzzer once crashed on,
// tests/fuzz/regressions/<target>/. The TUM and sequence inputs go through the fuzz harnesses
// themselves (tests/fuzz/harness_*.h, in-process); the scene, config and manifest inputs through
// the CLI a user would run (`jointrecon render`, `run --print-config`, `batch --emit-slurm`),
// which must answer 0 or 1 with a message, never crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "fuzz/harness_sequence.h"
#include "fuzz/harness_tum.h"
#include "io/json.h"
#include "support/test_util.h"

namespace jr {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> Inputs(const std::string& target) {
  std::vector<fs::path> out;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = test::SourceDir() / "tests" / "fuzz" / kind / target;
    if (!fs::exists(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.is_regular_file() && e.path().filename() != "README.md") out.push_back(e.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void Replay(const std::string& target, int (*one)(const uint8_t*, size_t)) {
  const auto inputs = Inputs(target);
  ASSERT_FALSE(inputs.empty()) << "no inputs for " << target;
  for (const fs::path& p : inputs) {
    SCOPED_TRACE(p.string());
    const std::string bytes = test::ReadFile(p);
    EXPECT_EQ(one(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), 0);
  }
}

class FuzzRegression : public ::testing::Test {
 protected:
  // The harnesses' scratch folder (TMPDIR/jr_fuzz_<pid>) lives for the process; removed here.
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(fuzz::Scratch(), ec);
  }
};

TEST_F(FuzzRegression, TumInputsParseOrFailCleanly) { Replay("tum", &fuzz::FuzzTumOne); }

TEST_F(FuzzRegression, CorruptedSequenceInputsLoadOrFailCleanly) {
  Replay("sequence", &fuzz::FuzzSequenceOne);
}

// Found by fuzz_config (tests/fuzz/regressions/config/leading_dot_*): a --set key starting with
// '.' looped forever, nesting the override deeper each turn.
TEST(FuzzRegressionFixes, SetKeyWithALeadingDotIsAnErrorNotAHang) {
  Json j = {{"a", 1}};
  try {
    ApplySetOverride(j, ".a=1");
    FAIL() << "accepted a key with an empty first component";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty key component"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ApplySetOverride(j, "a.=1"), Error);
  EXPECT_EQ(j, Json({{"a", 1}}));
}

class FuzzRegressionCli : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = (test::BinDir() / "jointrecon").string();
    if (!fs::exists(bin_)) GTEST_SKIP() << "jointrecon not built at " << bin_;
  }
  // Exit 0 or 1 (a clear error), never a signal, a usage error or a sanitizer report.
  void ExpectCleanExit(const std::string& cmd, const fs::path& input) {
    std::string log;
    const int rc = test::RunCommand(cmd + " 2>&1", &log);
    EXPECT_TRUE(rc == 0 || rc == 1) << input << ": exit " << rc << "\n" << log;
    if (rc == 1) {
      EXPECT_NE(log.find("error"), std::string::npos) << input << "\n" << log;
    }
  }
  std::string bin_;
  test::TempDir tmp_;
};

TEST_F(FuzzRegressionCli, SceneInputsRenderOrFailCleanly) {
  // The scene sits next to a link to the shipped assets, so its asset paths resolve as in scenes/.
  fs::create_directory_symlink(test::SourceDir() / "scenes" / "assets", tmp_ / "assets");
  int i = 0;
  for (const fs::path& p : Inputs("scene")) {
    const fs::path scene = tmp_ / ("scene" + std::to_string(i) + ".json");
    fs::copy_file(p, scene);
    ExpectCleanExit(bin_ + " render " + scene.string() + " --out " +
                        (tmp_ / ("seq" + std::to_string(i++))).string() +
                        " --frames 1 --no-noise --quiet",
                    p);
  }
  EXPECT_GT(i, 0);
}

// The config inputs' first byte is the mode (tests/fuzz/harness of fuzz_config.cpp): 0 a config
// file, 1 --set lines, 2 a config line then --set lines.
TEST_F(FuzzRegressionCli, ConfigInputsResolveOrFailCleanly) {
  int i = 0;
  for (const fs::path& p : Inputs("config")) {
    const std::string bytes = test::ReadFile(p);
    if (bytes.empty()) continue;
    const int mode = static_cast<unsigned char>(bytes[0]) % 3;
    std::vector<std::string> lines;
    std::string rest = bytes.substr(1), config;
    if (mode == 0) {
      config = rest;
    } else {
      std::istringstream in(rest);
      std::string line;
      while (std::getline(in, line)) lines.push_back(line);
      if (mode == 2 && !lines.empty()) {
        config = lines.front();
        lines.erase(lines.begin());
      }
    }
    const fs::path cfg = tmp_ / ("c" + std::to_string(i++) + ".json");
    std::string cmd = bin_ + " run /nonexistent --print-config";
    if (mode != 1) {
      test::WriteFile(cfg, config);
      cmd += " --config " + cfg.string();
    }
    for (const std::string& l : lines) {
      if (l.find('\'') != std::string::npos || l.find('\0') != std::string::npos) continue;
      cmd += " --set '" + l + "'";
    }
    ExpectCleanExit(cmd, p);
  }
  EXPECT_GT(i, 0);
}

TEST_F(FuzzRegressionCli, ManifestInputsLoadOrFailCleanly) {
  // Like the fuzzer's scratch folder: two (empty) sequence folders, a scene and a config.
  fs::create_directories(tmp_ / "seqA");
  fs::create_directories(tmp_ / "seqB");
  test::WriteFile(tmp_ / "scene.json", "{}");
  test::WriteFile(tmp_ / "config.json", R"({"ba": {"mode": "sync"}})");
  int i = 0;
  for (const fs::path& p : Inputs("manifest")) {
    const fs::path m = tmp_ / ("m" + std::to_string(i) + ".json");
    fs::copy_file(p, m);
    ExpectCleanExit(bin_ + " batch " + m.string() + " --out " +
                        (tmp_ / ("out" + std::to_string(i))).string() + " --emit-slurm " +
                        (tmp_ / ("s" + std::to_string(i))).string() + ".sbatch --quiet",
                    p);
    ++i;
  }
  EXPECT_GT(i, 0);
}

}  // namespace
}  // namespace jr
