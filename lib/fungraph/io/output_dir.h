#pragma once
// Output folders: creating them with clear errors, staging a folder so a failed run leaves nothing
// (or the previous complete folder), and the lock that keeps two runs from writing one folder.
// The guarantees these give are listed in docs/conventions.md ("Guarantees").

#include <filesystem>
#include <string>
#include <vector>

namespace fungraph::io {

// Creates `dir` and its parents. Throws a kOutput Error (exit 5) naming the path part that is in
// the way: a file where a folder is needed, or a folder that cannot be written (read-only).
void CreateOutputFolder(const std::filesystem::path& dir);

// Creates `dir` (and parents). Throws kOutput if it is a file, or exists and is not empty
// without `overwrite`.
void PrepareOutputDir(const std::filesystem::path& dir, bool overwrite);

// A folder written under a hidden temporary name beside its target ("<parent>/.<name>.partial-
// <pid>-<n>") and moved into place by Commit(). Destroyed without Commit() (an exception, a
// failed step), the staging folder is removed and the target keeps its previous state. A staging
// folder left by a killed process is removed by the next StagedOutputDir of the same target.
class StagedOutputDir {
 public:
  enum class Commit { kReplaceFolder, kReplaceEntries };
  // kReplaceFolder: the target becomes exactly the staged folder (the old one is removed).
  // kReplaceEntries: each staged entry replaces the target's entry of that name, the target's
  // other entries stay (a folder shared with other outputs, e.g. `slice --out . --overwrite`).
  // Throws kOutput like PrepareOutputDir when the target is a file, or is not empty without
  // `overwrite`.
  StagedOutputDir(std::filesystem::path target, bool overwrite,
                  Commit mode = Commit::kReplaceFolder);
  ~StagedOutputDir();
  StagedOutputDir(const StagedOutputDir&) = delete;
  StagedOutputDir& operator=(const StagedOutputDir&) = delete;

  // Where to write; becomes target() on Commit().
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  // Moves the staged content into place (renames only). Throws kOutput if a rename fails.
  void CommitToTarget();

 private:
  void RemoveStaleStagings() const;

  std::filesystem::path target_;
  std::filesystem::path staging_;
  Commit mode_;
  bool committed_ = false;
};

// An exclusive, non-blocking lock on an output path for the life of the object: a hidden lock
// file beside it ("<parent>/.<name>.fungraph-lock", never inside the output, so outputs compared
// byte for byte stay clean) held with flock(2). The kernel drops the lock when the process dies,
// so a run killed with SIGKILL blocks nobody; its file is reused. The file holds the holder's pid
// and command line, for the message a second writer gets (kOutput, exit 5).
class OutputLock {
 public:
  OutputLock(const std::filesystem::path& out, const std::string& command);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  const std::filesystem::path& lock_path() const { return lock_path_; }

 private:
  std::filesystem::path lock_path_;
  int fd_ = -1;
};

// The lock file OutputLock uses for `out`.
std::filesystem::path OutputLockPath(const std::filesystem::path& out);

}  // namespace fungraph::io
