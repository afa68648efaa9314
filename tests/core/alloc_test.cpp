#include "core/alloc.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace jr {
namespace {

// Restores an environment variable at scope exit.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    if (value != nullptr) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (had_) {
      setenv(name_.c_str(), old_.c_str(), 1);
    } else {
      unsetenv(name_.c_str());
    }
  }

 private:
  std::string name_, old_;
  bool had_ = false;
};

bool UnderSanitizer() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
  return true;
#endif
#endif
  return false;
}

TEST(Alloc, TheUsersOwnSettingsWinOverTheTuning) {
  {
    ScopedEnv off("JR_MALLOC_TUNING", "0");
    EXPECT_FALSE(TuneAllocatorForFrames());
  }
  {
    ScopedEnv unset("JR_MALLOC_TUNING", nullptr);
    ScopedEnv user("GLIBC_TUNABLES", "glibc.malloc.trim_threshold=1");
    EXPECT_FALSE(TuneAllocatorForFrames());
  }
}

TEST(Alloc, GlibcAcceptsTheThresholds) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "not glibc";
#endif
  // The sanitizers replace malloc; their mallopt accepts nothing.
  if (UnderSanitizer()) GTEST_SKIP() << "sanitizer allocator";
  ScopedEnv unset("JR_MALLOC_TUNING", nullptr);
  ScopedEnv no_tunables("GLIBC_TUNABLES", nullptr);
  EXPECT_TRUE(TuneAllocatorForFrames());
}

}  // namespace
}  // namespace jr
