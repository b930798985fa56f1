#include "fungraph/core/error.h"

#include <iostream>

namespace fungraph {
namespace {

std::string Compose(const std::string& file, const std::string& what, const std::string& value,
                    const std::string& hint) {
  std::string message;
  if (!file.empty()) message += file + ": ";
  message += what;
  if (!value.empty()) message += " (got '" + value + "')";
  if (!hint.empty()) message += "; " + hint;
  return message;
}

}  // namespace

Error::Error(ErrorKind kind, std::string file, std::string what, std::string value,
             std::string hint)
    : std::runtime_error(Compose(file, what, value, hint)),
      kind_(kind),
      file_(std::move(file)),
      value_(std::move(value)),
      hint_(std::move(hint)) {}

ExitCode Error::exit_code() const {
  switch (kind_) {
    case ErrorKind::kBadInput: return ExitCode::kBadInput;
    case ErrorKind::kMissingInput: return ExitCode::kMissingInput;
    case ErrorKind::kOutput: return ExitCode::kOutputError;
    case ErrorKind::kConfig: return ExitCode::kBadConfig;
    case ErrorKind::kUsage: return ExitCode::kUsage;
  }
  return ExitCode::kInternal;
}

void ThrowBadInput(const std::filesystem::path& file, const std::string& what,
                   const std::string& value, const std::string& hint) {
  throw Error(ErrorKind::kBadInput, file.string(), what, value, hint);
}

void ThrowMissingInput(const std::filesystem::path& file, const std::string& hint) {
  throw Error(ErrorKind::kMissingInput, file.string(), "cannot open (missing or unreadable)", {},
              hint);
}

void ThrowConfig(const std::string& source, const std::string& what, const std::string& value,
                 const std::string& hint) {
  throw Error(ErrorKind::kConfig, source, what, value, hint);
}

ExitCode ReportException(const std::exception& e, const std::string& program) {
  if (const auto* error = dynamic_cast<const Error*>(&e)) {
    std::cerr << program << ": error: " << error->what() << "\n";
    return error->exit_code();
  }
  std::cerr << program << ": internal error: " << e.what() << "\n";
  return ExitCode::kInternal;
}

}  // namespace fungraph
