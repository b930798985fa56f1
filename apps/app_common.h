#pragma once
// What every fungraph executable shares: --config / --set / --log-level / --threads, and the
// mapping of exceptions to documented exit codes (docs/conventions.md). Apps hold no algorithms.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fungraph/core/options.h"
#include "fungraph/io/output_dir.h"

namespace fungraph::app {

struct CommonFlags {
  std::string config_path;         // --config FILE (JSON of option groups)
  std::vector<std::string> sets;   // --set group.key=value (repeatable)
  std::string log_level = "info";  // --log-level
  int threads = 0;                 // --threads N (0 = all cores)
};

// Flag validators (a violation is a bad command line, exit 2, naming the flag, the value and the
// range). Unlike CLI::Range they reject NaN, infinities and, for counts, anything but an integer.
CLI::Validator NumberIn(double lo, double hi);   // a finite number in [lo, hi]
CLI::Validator CountIn(int64_t lo, int64_t hi);  // an integer in [lo, hi]

// Adds the common flags to `app` (or a subcommand).
void AddCommonFlags(CLI::App& app, CommonFlags& flags);
// Applies log level and thread count; loads the config with the overrides.
Config LoadConfig(const CommonFlags& flags);

// Limits TBB to `threads` (0 = default) for the lifetime of the returned object.
std::shared_ptr<void> LimitThreads(int threads);

// Parses argv with CLI11, runs `body`, and maps any exception to an exit code.
int Run(CLI::App& app, int argc, char** argv, const std::function<void()>& body);

// The command line as one line (for lock files and messages), at most 300 characters.
std::string CommandLine(int argc, char** argv);

// Takes the exclusive lock on output path `out` for the rest of the run (io::OutputLock): a second
// run writing the same `out` exits 5 naming this one.
std::unique_ptr<io::OutputLock> LockOutput(const std::filesystem::path& out, int argc, char** argv);

// Writes "<dir>/config_used.json": the options actually used, the inputs and the command line.
void WriteConfigUsed(const std::filesystem::path& path, const Config& config, int argc, char** argv,
                     const nlohmann::json& inputs = nlohmann::json::object());

}  // namespace fungraph::app
