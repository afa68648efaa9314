#pragma once
// Shared test fixtures: a self-deleting temporary folder and paths into the source tree.
#include <filesystem>
#include <string>

namespace jr::test {

namespace fs = std::filesystem;

// A fresh, empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
};

fs::path SourceDir();  // the repository root
fs::path BinDir();     // build/bin (the jointrecon binary)
std::string ReadFile(const fs::path& p);
void WriteFile(const fs::path& p, const std::string& s);
// Runs a shell command, returns its exit status (0-255), stdout+stderr into *output.
int RunCommand(const std::string& cmd, std::string* output = nullptr);

}  // namespace jr::test
