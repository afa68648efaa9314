#pragma once
// Minimal levelled logging to stderr. Library code logs; only cli prints to stdout.
#include <string>

#include "core/error.h"

namespace jr {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3, kQuiet = 4 };

void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
void LogMessage(LogLevel level, const std::string& msg);

template <typename... Args>
void LogInfo(const Args&... args) {
  if (GetLogLevel() <= LogLevel::kInfo) LogMessage(LogLevel::kInfo, detail::Concat(args...));
}
template <typename... Args>
void LogWarn(const Args&... args) {
  if (GetLogLevel() <= LogLevel::kWarn) LogMessage(LogLevel::kWarn, detail::Concat(args...));
}
template <typename... Args>
void LogDebug(const Args&... args) {
  if (GetLogLevel() <= LogLevel::kDebug) LogMessage(LogLevel::kDebug, detail::Concat(args...));
}

}  // namespace jr
