#pragma once
// Levelled logging to stderr. Apps set the level from --log-level / FUNGRAPH_LOG_LEVEL.

#include <sstream>
#include <string>
#include <string_view>

namespace fungraph {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3, kQuiet = 4 };

void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
// "debug", "info", "warn", "error", "quiet"; throws a kUsage Error otherwise.
LogLevel ParseLogLevel(std::string_view name);
// Writes one line "[level] message" atomically (thread-safe).
void LogLine(LogLevel level, const std::string& message);

namespace detail {
template <typename... Args>
std::string Concat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}
}  // namespace detail

template <typename... Args>
void LogDebug(const Args&... args) {
  if (GetLogLevel() <= LogLevel::kDebug) LogLine(LogLevel::kDebug, detail::Concat(args...));
}
template <typename... Args>
void LogInfo(const Args&... args) {
  if (GetLogLevel() <= LogLevel::kInfo) LogLine(LogLevel::kInfo, detail::Concat(args...));
}
template <typename... Args>
void LogWarn(const Args&... args) {
  if (GetLogLevel() <= LogLevel::kWarn) LogLine(LogLevel::kWarn, detail::Concat(args...));
}
template <typename... Args>
void LogError(const Args&... args) {
  if (GetLogLevel() <= LogLevel::kError) LogLine(LogLevel::kError, detail::Concat(args...));
}

}  // namespace fungraph
