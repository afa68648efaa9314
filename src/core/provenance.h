#pragma once
// Where a result came from: the running executable's folder and the git commit of a checkout.
#include <filesystem>
#include <string>

namespace jr {

// The folder of the running executable (/proc/self/exe); empty when it cannot be read.
std::filesystem::path ExeDir();

// HEAD of the git checkout containing dir (40 hex digits), or "" (no git, not a checkout).
std::string GitCommitOf(const std::filesystem::path& dir);

}  // namespace jr
