#include "fungraph/io/output_dir.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "fungraph/core/error.h"

namespace fungraph::io {
namespace fs = std::filesystem;
namespace {

// Absolute and normalised, without a trailing separator ("out/" and "out/." name "out").
fs::path Normal(const fs::path& p) {
  fs::path n = fs::absolute(p).lexically_normal();
  if (n.filename().empty() && n.has_relative_path()) n = n.parent_path();
  return n;
}

[[noreturn]] void ThrowCannotCreate(const fs::path& dir, const fs::path& blocker,
                                    const std::string& why) {
  throw Error(ErrorKind::kOutput, dir.string(), "cannot create the output folder",
              blocker.string() + ": " + why);
}

// ".<name><suffix>": the hidden names beside an output (built by appending: GCC 12 warns
// falsely, -Wrestrict, on "." + std::string).
std::string HiddenName(const fs::path& name, const std::string& suffix) {
  std::string hidden = ".";
  hidden += name.string();
  hidden += suffix;
  return hidden;
}

bool ProcessAlive(long pid) {
  return pid > 0 && (kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
}

// The pid in a staging name ".<name>.partial-<pid>-<n>", or -1.
long StagingPid(const std::string& file_name, const std::string& prefix) {
  if (file_name.rfind(prefix, 0) != 0) return -1;
  try {
    return std::stol(file_name.substr(prefix.size()));
  } catch (const std::exception&) {
    return -1;
  }
}

void RenameOrThrow(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec)
    throw Error(ErrorKind::kOutput, to.string(), "cannot move the finished output into place",
                ec.message(), "from " + from.string());
}

}  // namespace

void CreateOutputFolder(const fs::path& dir) {
  const fs::path target = Normal(dir);
  std::error_code ec;
  if (fs::is_directory(target, ec)) return;
  // The deepest existing part decides: a file in the way, or a folder we may not write.
  fs::path existing = target;
  while (existing.has_relative_path() && !fs::exists(existing, ec))
    existing = existing.parent_path();
  if (!fs::is_directory(existing, ec))
    ThrowCannotCreate(dir, existing,
                      fs::is_regular_file(existing, ec) ? "is a file, not a folder"
                                                        : "exists and is not a folder");
  fs::create_directories(target, ec);
  if (ec) ThrowCannotCreate(dir, existing, ec.message());
}

void PrepareOutputDir(const fs::path& dir, bool overwrite) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw Error(ErrorKind::kOutput, dir.string(), "output path exists and is not a folder");
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec) && !overwrite)
    throw Error(ErrorKind::kOutput, dir.string(), "output folder exists and is not empty", {},
                "pass --overwrite to write into it");
  CreateOutputFolder(dir);
}

StagedOutputDir::StagedOutputDir(fs::path target, bool overwrite, Commit mode)
    : target_(Normal(target)), mode_(mode) {
  static std::atomic<uint64_t> counter{0};
  std::error_code ec;
  if (fs::exists(target_, ec) && !fs::is_directory(target_, ec))
    throw Error(ErrorKind::kOutput, target_.string(), "output path exists and is not a folder");
  if (fs::is_directory(target_, ec) && !fs::is_empty(target_, ec) && !overwrite)
    throw Error(ErrorKind::kOutput, target_.string(), "output folder exists and is not empty", {},
                "pass --overwrite to replace it");
  CreateOutputFolder(target_.parent_path());
  RemoveStaleStagings();
  staging_ = target_.parent_path() /
             HiddenName(target_.filename(),
                        ".partial-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(staging_, ec);
  fs::create_directory(staging_, ec);
  if (ec)
    throw Error(ErrorKind::kOutput, staging_.string(), "cannot create the staging folder",
                ec.message());
}

StagedOutputDir::~StagedOutputDir() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void StagedOutputDir::RemoveStaleStagings() const {
  const std::string prefix = HiddenName(target_.filename(), ".partial-");
  std::error_code ec;
  for (fs::directory_iterator it(target_.parent_path(), ec), end; !ec && it != end;
       it.increment(ec)) {
    const long pid = StagingPid(it->path().filename().string(), prefix);
    if (pid > 0 && pid != getpid() && !ProcessAlive(pid)) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}

void StagedOutputDir::CommitToTarget() {
  std::error_code ec;
  const bool target_has_entries = fs::is_directory(target_, ec) && !fs::is_empty(target_, ec);
  if (mode_ == Commit::kReplaceEntries && target_has_entries) {
    for (const auto& entry : fs::directory_iterator(staging_)) {
      const fs::path dst = target_ / entry.path().filename();
      fs::remove_all(dst, ec);
      RenameOrThrow(entry.path(), dst);
    }
    fs::remove_all(staging_, ec);
    committed_ = true;
    return;
  }
  // The old folder steps aside under a hidden name and goes only once the new one is in place.
  const fs::path old = staging_.string() + ".old";
  const bool had_target = fs::exists(target_, ec);
  if (had_target) RenameOrThrow(target_, old);
  try {
    RenameOrThrow(staging_, target_);
  } catch (...) {
    if (had_target) fs::rename(old, target_, ec);
    throw;
  }
  committed_ = true;
  if (had_target) fs::remove_all(old, ec);
}

fs::path OutputLockPath(const fs::path& out) {
  const fs::path n = Normal(out);
  if (!n.has_relative_path()) return n / ".fungraph-lock";
  return n.parent_path() / HiddenName(n.filename(), ".fungraph-lock");
}

OutputLock::OutputLock(const fs::path& out, const std::string& command)
    : lock_path_(OutputLockPath(out)) {
  CreateOutputFolder(lock_path_.parent_path());
  // A holder unlinks the file before it unlocks, so a lock taken on an unlinked file is retried
  // on the file now at the path (the usual flock + unlink protocol).
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
      throw Error(ErrorKind::kOutput, lock_path_.string(), "cannot create the output lock file",
                  std::strerror(errno), "for " + out.string());
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      char holder[512] = {0};
      const ssize_t n = pread(fd, holder, sizeof holder - 1, 0);
      close(fd);
      std::string who = n > 0 ? std::string(holder, static_cast<size_t>(n)) : "pid unknown";
      while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
      throw Error(
          ErrorKind::kOutput, out.string(),
          "another fungraph run (" + who + ") is writing " + out.string(), {},
          "wait for it to finish, or pick another --out (lock " + lock_path_.string() + ")");
    }
    struct stat held {
    }, at_path{};
    if (fstat(fd, &held) == 0 && stat(lock_path_.c_str(), &at_path) == 0 &&
        held.st_ino == at_path.st_ino && held.st_dev == at_path.st_dev) {
      const std::string text = "pid " + std::to_string(getpid()) + ", command " + command + "\n";
      if (ftruncate(fd, 0) != 0 || pwrite(fd, text.data(), text.size(), 0) < 0) {
        // The lock holds without its note; a second writer is still refused.
      }
      fd_ = fd;
      return;
    }
    close(fd);
  }
  throw Error(ErrorKind::kOutput, lock_path_.string(), "cannot take the output lock",
              "the lock file keeps being replaced");
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  unlink(lock_path_.c_str());
  close(fd_);
}

}  // namespace fungraph::io
