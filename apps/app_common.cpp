#include "app_common.h"

#include <tbb/global_control.h>

#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"

namespace fungraph::app {

namespace {

std::string Shown(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

CLI::Validator NumberIn(double lo, double hi) {
  const std::string range = "[" + Shown(lo) + ", " + Shown(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        double v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        if (ec != std::errc() || ptr != end || !std::isfinite(v))
          return "'" + text + "' is not a finite number (expected one in " + range + ")";
        if (v < lo || v > hi) return "'" + text + "' is outside " + range;
        return {};
      },
      "NUMBER in " + range);
}

CLI::Validator CountIn(int64_t lo, int64_t hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        int64_t v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        if (ec != std::errc() || ptr != end)
          return "'" + text + "' is not an integer (expected one in " + range + ")";
        if (v < lo || v > hi) return "'" + text + "' is outside " + range;
        return {};
      },
      "INT in " + range);
}

void AddCommonFlags(CLI::App& app, CommonFlags& flags) {
  app.add_option("--config", flags.config_path,
                 "JSON config of option groups (e.g. configs/paper.json)");
  app.add_option("--set", flags.sets, "Override an option: group.key=value (repeatable)");
  app.add_option("--log-level", flags.log_level, "debug, info, warn, error or quiet")
      ->capture_default_str();
  app.add_option("--threads", flags.threads, "Worker threads (0 = all cores)")
      ->check(CountIn(0, 1024))
      ->capture_default_str();
}

Config LoadConfig(const CommonFlags& flags) {
  SetLogLevel(ParseLogLevel(flags.log_level));
  Config config = flags.config_path.empty() ? Config() : Config::FromFile(flags.config_path);
  config.AddOverrides(flags.sets);
  return config;
}

std::shared_ptr<void> LimitThreads(int threads) {
  if (threads < 0)
    throw Error(ErrorKind::kUsage, {}, "--threads must be >= 0", std::to_string(threads));
  if (threads == 0) return nullptr;
  return std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<size_t>(threads));
}

int Run(CLI::App& app, int argc, char** argv, const std::function<void()>& body) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : static_cast<int>(ExitCode::kUsage);
  }
  try {
    body();
    return static_cast<int>(ExitCode::kOk);
  } catch (const std::exception& e) {
    return static_cast<int>(ReportException(e, app.get_name()));
  }
}

std::string CommandLine(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    if (i > 0) line += ' ';
    line += argv[i];
  }
  if (line.size() > 300) line = line.substr(0, 297) + "...";
  for (char& ch : line)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return line;
}

std::unique_ptr<io::OutputLock> LockOutput(const std::filesystem::path& out, int argc,
                                           char** argv) {
  return std::make_unique<io::OutputLock>(out, CommandLine(argc, argv));
}

void WriteConfigUsed(const std::filesystem::path& path, const Config& config, int argc, char** argv,
                     const nlohmann::json& inputs) {
  nlohmann::json j;
  j["format"] = "fungraph-config-used";
  j["version"] = 1;
  j["config_source"] = config.source();
  j["options"] = config.Used();
  j["inputs"] = inputs;
  std::vector<std::string> args(argv, argv + argc);
  j["command_line"] = args;
  io::WriteJsonAtomically(path, j);
}

}  // namespace fungraph::app
