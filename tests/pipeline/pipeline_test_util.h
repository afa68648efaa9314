#pragma once
// Shared by the pipeline tests: the jointrecon binary, a pipeline run through the library
// (RunPipeline, what `jointrecon run` calls; seed 5, the committed vocabulary, BA sync), and
// its score by `jointrecon eval`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/json.h"
#include "io/sequence.h"
#include "pipeline/config.h"
#include "pipeline/run.h"
#include "support/test_util.h"

namespace jr::test {

inline std::string Bin() { return (BinDir() / "jointrecon").string(); }

inline RunSummary RunOn(const std::filesystem::path& seq, const std::filesystem::path& out,
                        std::vector<std::string> sets = {}, uint64_t seed = 5) {
  // Deterministic unless a test asks for another BA mode (the run command's default is async).
  sets.insert(sets.begin(), "ba.mode=sync");
  ResolvedConfig rc = ResolvePipelineConfig("", sets);
  rc.options.vocabulary = (SourceDir() / "scenes/vocab/default_k64.vocab").string();
  RunOptions ro;
  ro.out_dir = out;
  ro.overwrite = true;
  ro.seed = seed;
  ro.config = rc.json;
  ro.pipeline = rc.options;
  ro.progress = false;
  return RunPipeline(Sequence::Open(seq), ro);
}

// The data rows of a CSV file (its header skipped), each split at commas.
inline std::vector<std::vector<std::string>> CsvRows(const std::filesystem::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  EXPECT_TRUE(in.good()) << "cannot read " << file;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string>& cells = rows.emplace_back();
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  }
  return rows;
}

// Scores RUN against SEQ with `jointrecon eval` (expects exit 0) and returns metrics.json.
inline Json Eval(const std::filesystem::path& run, const std::filesystem::path& seq) {
  std::string log;
  EXPECT_EQ(RunCommand(Bin() + " eval " + run.string() + " --gt " + seq.string() + " 2>&1", &log),
            0)
      << log;
  return LoadJsonFile(run / "metrics.json");
}

}  // namespace jr::test
