#pragma once
// File-system helpers that keep outputs whole: a file is written to a temporary name and renamed
// into place; an output folder is built under a temporary name and renamed at the end.
#include <filesystem>
#include <string>

namespace jr {

namespace fs = std::filesystem;

// Reads a whole file; throws jr::Error naming the file when it cannot be read.
std::string ReadFileToString(const fs::path& path);

// Writes data to path atomically (temp file in the same folder, fsync, rename).
// Throws jr::Error naming the file on failure (e.g. disk full) and leaves no partial file.
void WriteFileAtomic(const fs::path& path, const std::string& data);

// Why a write to path may have failed when the writer (e.g. cv::imwrite) says only that it did:
// " (no space left on device: N KiB free on its filesystem)" when the filesystem is (nearly) full,
// else " (<strerror(errno)>)" when errno is set, else "". For appending to an error message.
std::string WriteFailureReason(const fs::path& path);

// An output folder written under a temporary sibling name and renamed into place by Commit().
// If Commit() is never called (an exception, a crash) the temporary folder is removed by the
// destructor, or left with a ".partial-" prefix that a later run ignores and replaces.
class StagedDir {
 public:
  // Fails if final_dir exists and overwrite is false.
  StagedDir(const fs::path& final_dir, bool overwrite);
  ~StagedDir();
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;

  const fs::path& path() const { return tmp_; }
  const fs::path& final_path() const { return final_; }
  void Commit();

 private:
  fs::path final_;
  fs::path tmp_;
  bool overwrite_;
  bool committed_ = false;
};

}  // namespace jr
