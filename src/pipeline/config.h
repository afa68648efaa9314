#pragma once
// The JSON config of `jointrecon run` <-> PipelineOptions, one key per options field:
//   {"frontend": {...}, "vocabulary": "...", "registration": {"frame": {...}, "segment": {...}},
//    "mapping": {...}, "detection": {...}, "init": {...}, "ba": {...}, "min_object_inliers": 12}
// The defaults JSON is generated from the in-class defaults, so every option is listed; user
// files and --set overrides merge strictly into it (unknown keys and wrong types are errors).
#include <string>
#include <vector>

#include "io/json.h"
#include "pipeline/options.h"

namespace jr {

Json PipelineOptionsToJson(const PipelineOptions& options);
// Reads a complete config (as produced by PipelineOptionsToJson, possibly merged). Throws
// jr::Error naming "<source>.<field>" for missing fields or wrong types.
PipelineOptions PipelineOptionsFromJson(const Json& j, const std::string& source);

// Defaults, then the config file (if not empty), then each "a.b=value" override, then Check().
// Returns the resolved options and the fully resolved JSON.
struct ResolvedConfig {
  PipelineOptions options;
  Json json;
};
ResolvedConfig ResolvePipelineConfig(const std::string& config_file,
                                     const std::vector<std::string>& set_overrides);

// The documented fast preset (docs/pipeline.md) as `--set` assignments, applied before the
// user's own: SIFT without its upsampled octave, bundle adjustment over the last 10 keyframes.
std::vector<std::string> FastPresetSets();

// The front-end options of the default pipeline config with `--set` assignments applied, for the
// front-end-only commands (inspect, fescore). Every key must start with "frontend."; other keys
// and bad values are jr::Error naming the key. `fast`: the front-end part of FastPresetSets()
// first. num_threads is left to the caller.
FrontendOptions ResolveFrontendOptions(const std::vector<std::string>& set_overrides,
                                       bool fast = false);

}  // namespace jr
