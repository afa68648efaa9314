#pragma once
// The batch manifest (docs/batch.md): which sequences, which base config, which grid of overrides
// and which seeds. Loading is strict: every error names the manifest file and the field, and all
// checks happen before any run starts.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/json.h"

namespace jr::batch {

// One input of the batch: a sequence folder, or a scene file rendered on demand.
struct SequenceSpec {
  std::string name;            // unique in the manifest; the "sequence" column of the results
  std::filesystem::path path;  // absolute: the folder, or the scene .json
  bool is_scene = false;       // path is a scene description to render (jointrecon render)
  std::optional<int64_t> render_seed;  // scenes only: render --seed
  std::optional<int> frames;           // scenes only: render --frames
  bool noise = true;                   // scenes only: false renders with --no-noise
};

struct Manifest {
  std::filesystem::path file;  // the manifest itself (absolute)
  std::string name;            // free label, default: the file's stem
  std::vector<SequenceSpec> sequences;
  Json config = Json::object();  // overrides of the pipeline defaults ("config": file or object)
  // Dotted config key -> the values to sweep; the runs are the cartesian product, keys in sorted
  // order with the last key varying fastest.
  std::vector<std::pair<std::string, std::vector<Json>>> grid;
  std::vector<std::string> set;  // "key=value" applied on top of every run (then --set)
  std::vector<std::optional<int64_t>> seeds = {std::nullopt};  // nullopt: the run's default seed
  int repeats = 1;                     // runs of each (sequence, overrides, seed), for timing
  double timeout_s = 0;                // s per run (run + eval), 0: none
  std::vector<std::string> eval_args;  // extra arguments of jointrecon eval
  std::filesystem::path cache_dir;     // rendered-scene cache; empty: the caller decides
  Json canonical;                      // the parsed manifest with resolved paths (fingerprint)
};

// Parses and checks the manifest's structure: not JSON, unknown keys, wrong types, empty grid
// lists, duplicate sequence names and missing sequence files are errors naming the field.
// Relative paths are relative to the manifest's folder.
Manifest LoadManifest(const std::filesystem::path& file);

// One grid point: dotted key -> value, as an object (for rows and pairing in compare).
std::vector<Json> ExpandGrid(const Manifest& manifest);

// defaults <- manifest.config <- grid point <- manifest.set <- extra_sets. Unknown keys and values
// of the wrong type throw jr::Error naming the manifest and the field (e.g. "grid.a.b[2]").
Json ResolveConfig(const Json& defaults, const Manifest& manifest, const Json& grid_point,
                   const std::vector<std::string>& extra_sets);

// "a.b=0.3;c=true": the overrides of a grid point as one readable, canonical string.
std::string FormatOverrides(const Json& grid_point);

}  // namespace jr::batch
