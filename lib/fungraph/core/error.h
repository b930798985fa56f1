#pragma once
// One exception type for every user-facing failure. It names the file, the offending value and
// what was expected, so a user can fix the input without reading our code.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace fungraph {

// Exit codes of every fungraph executable (documented in docs/conventions.md).
enum class ExitCode : int {
  kOk = 0,
  kInternal = 1,      // a bug: an invariant failed or an unexpected exception escaped
  kUsage = 2,         // bad command line (CLI11 parse errors, unknown --set keys)
  kBadInput = 3,      // an input file exists but its content is wrong
  kMissingInput = 4,  // an input file or folder does not exist or cannot be opened
  kOutputError = 5,   // an output cannot be written (exists and not --overwrite, disk full)
  kBadConfig = 6,     // a config file or option value fails validation
};

enum class ErrorKind { kBadInput, kMissingInput, kOutput, kConfig, kUsage };

class Error : public std::runtime_error {
 public:
  // `file` may be empty when no file is involved (e.g. a command-line value).
  Error(ErrorKind kind, std::string file, std::string what, std::string value = {},
        std::string hint = {});

  ErrorKind kind() const { return kind_; }
  const std::string& file() const { return file_; }
  const std::string& value() const { return value_; }
  const std::string& hint() const { return hint_; }
  ExitCode exit_code() const;

 private:
  ErrorKind kind_;
  std::string file_;
  std::string value_;
  std::string hint_;
};

// Shorthands for the common cases.
[[noreturn]] void ThrowBadInput(const std::filesystem::path& file, const std::string& what,
                                const std::string& value = {}, const std::string& hint = {});
[[noreturn]] void ThrowMissingInput(const std::filesystem::path& file,
                                    const std::string& hint = {});
[[noreturn]] void ThrowConfig(const std::string& source, const std::string& what,
                              const std::string& value = {}, const std::string& hint = {});

// Maps any exception to the documented exit code, printing one clear line to stderr.
ExitCode ReportException(const std::exception& e, const std::string& program);

}  // namespace fungraph
