#pragma once
// Runs the pipeline over a sequence and writes the run folder of docs/run-folder.md into a
// staged folder (renamed into place at the end, so nothing is ever half-written). Reads only
// the sequence's inputs (rgb, depth, intrinsics): never groundtruth.txt, masks or objects/.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "io/json.h"
#include "io/sequence.h"
#include "pipeline/options.h"

namespace jr {

struct RunOptions {
  std::filesystem::path out_dir;
  bool overwrite = false;
  uint64_t seed = 0;
  Json config = Json::object();  // the resolved pipeline config (written to config.json)
  PipelineOptions pipeline;      // the same, as options
  std::string git_commit;        // empty: null in config.json
  int max_frames = 0;            // process only the first n frames, 0 = all
  bool progress = true;          // progress and events on stderr
};

struct RunSummary {
  int frames = 0, ok = 0, lost = 0, skipped = 0;
  int maps = 0;
  double wall_time_s = 0.0;
  double peak_rss_mb = 0.0;
  std::vector<std::string> events;
  std::string Format() const;  // a few lines for stdout
};

// Throws jr::Error on unusable inputs (missing vocabulary, bad init mask, an existing output
// folder without overwrite). Per-frame problems (unreadable image, wrong size, no features) are
// logged, recorded in frames.csv and the run goes on.
RunSummary RunPipeline(const Sequence& seq, const RunOptions& options);

}  // namespace jr
