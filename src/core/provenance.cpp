#include "core/provenance.h"

#include <unistd.h>

#include <cstdio>
#include <system_error>

namespace jr {

std::filesystem::path ExeDir() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : p.parent_path();
}

std::string GitCommitOf(const std::filesystem::path& dir) {
  const std::string cmd = "git -C '" + dir.string() + "' rev-parse HEAD 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "";
  char buf[128] = {0};
  std::string out;
  if (std::fgets(buf, sizeof buf, p)) out = buf;
  const int rc = pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (rc != 0 || out.size() != 40) return "";
  return out;
}

}  // namespace jr
