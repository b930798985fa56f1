#include "fungraph/core/logging.h"

#include <atomic>
#include <cstdlib>
#include <iostream>
#include <mutex>

#include "fungraph/core/error.h"

namespace fungraph {
namespace {

LogLevel InitialLevel() {
  const char* env = std::getenv("FUNGRAPH_LOG_LEVEL");
  if (!env) return LogLevel::kInfo;
  try {
    return ParseLogLevel(env);
  } catch (const Error&) {
    return LogLevel::kInfo;
  }
}

std::atomic<LogLevel>& Level() {
  static std::atomic<LogLevel> level{InitialLevel()};
  return level;
}

std::mutex& StderrMutex() {
  static std::mutex m;
  return m;
}

}  // namespace

void SetLogLevel(LogLevel level) { Level() = level; }
LogLevel GetLogLevel() { return Level(); }

LogLevel ParseLogLevel(std::string_view name) {
  if (name == "debug") return LogLevel::kDebug;
  if (name == "info") return LogLevel::kInfo;
  if (name == "warn") return LogLevel::kWarn;
  if (name == "error") return LogLevel::kError;
  if (name == "quiet") return LogLevel::kQuiet;
  throw Error(ErrorKind::kUsage, {}, "unknown log level", std::string(name),
              "expected debug, info, warn, error or quiet");
}

void LogLine(LogLevel level, const std::string& message) {
  static constexpr const char* kNames[] = {"debug", "info", "warn", "error", "quiet"};
  std::lock_guard<std::mutex> lock(StderrMutex());
  std::cerr << "[" << kNames[static_cast<int>(level)] << "] " << message << "\n";
}

}  // namespace fungraph
