#include "core/fs.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.h"
#include "core/rng.h"

namespace jr {

std::string ReadFileToString(const fs::path& path) {
  // One read into a buffer of the file's size (a stringstream copy was 2-3x slower on the
  // batch's sequence checksum, which reads every image of a sequence).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  JR_CHECK(fd >= 0, path.string(), ": cannot open for reading (", std::strerror(errno), ")");
  std::string data;
  struct stat st {};
  if (::fstat(fd, &st) == 0 && st.st_size > 0) data.reserve(static_cast<size_t>(st.st_size));
  char chunk[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      JR_CHECK(false, path.string(), ": read error (", std::strerror(err), ")");
    }
    if (n == 0) break;
    data.append(chunk, static_cast<size_t>(n));
  }
  ::close(fd);
  return data;
}

std::string WriteFailureReason(const fs::path& path) {
  const int err = errno;
  struct statvfs vfs {};
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (::statvfs(dir.c_str(), &vfs) == 0) {
    const unsigned long long free_b = static_cast<unsigned long long>(vfs.f_bavail) *
                                      static_cast<unsigned long long>(vfs.f_frsize);
    // An image writer buffers about 64 KiB; less than 1 MiB left means the disk is the cause.
    if (free_b < (1ull << 20))
      return " (no space left on device: " + std::to_string(free_b / 1024) +
             " KiB free on its filesystem)";
  }
  if (err != 0) return std::string(" (") + std::strerror(err) + ")";
  return "";
}

void WriteFileAtomic(const fs::path& path, const std::string& data) {
  const fs::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  JR_CHECK(fd >= 0, path.string(), ": cannot create (", std::strerror(errno), ")");
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      JR_FAIL(path.string(), ": write failed (", std::strerror(err), ")");
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    JR_FAIL(path.string(), ": write failed (", std::strerror(err), ")");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    JR_FAIL(path.string(), ": rename failed (", std::strerror(err), ")");
  }
}

StagedDir::StagedDir(const fs::path& final_dir, bool overwrite)
    : final_(fs::absolute(final_dir).lexically_normal()), overwrite_(overwrite) {
  if (final_.filename().empty()) final_ = final_.parent_path();
  JR_CHECK(overwrite || !fs::exists(final_), final_.string(),
           ": output folder exists (use --force to replace it)");
  std::error_code ec;
  fs::create_directories(final_.parent_path(), ec);
  JR_CHECK(!ec, final_.parent_path().string(), ": cannot create folder (", ec.message(), ")");
  Rng rng(static_cast<uint64_t>(::getpid()) ^ static_cast<uint64_t>(::time(nullptr)));
  tmp_ = final_.parent_path() /
         (".partial-" + final_.filename().string() + "-" + std::to_string(rng.NextU64() % 1000000));
  fs::create_directories(tmp_, ec);
  JR_CHECK(!ec, tmp_.string(), ": cannot create folder (", ec.message(), ")");
}

StagedDir::~StagedDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
}

void StagedDir::Commit() {
  std::error_code ec;
  if (fs::exists(final_)) {
    JR_CHECK(overwrite_, final_.string(), ": output folder exists (use --force to replace it)");
    fs::remove_all(final_, ec);
    JR_CHECK(!ec, final_.string(), ": cannot remove old folder (", ec.message(), ")");
  }
  fs::rename(tmp_, final_, ec);
  JR_CHECK(!ec, final_.string(), ": cannot rename staged output into place (", ec.message(), ")");
  committed_ = true;
}

}  // namespace jr
