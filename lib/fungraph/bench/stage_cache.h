#pragma once
// The benchmark's stage cache: each stage output (a synthetic scene, a detections file, a graph,
// an answers file, a submission) lives in <root>/<stage>/<key>/, where the key is a hash of
// exactly the inputs and options that stage reads (and of the executable, so a rebuilt binary
// never reuses stale results). A stage is made in <key>.tmp-<pid>/ and renamed into place once
// complete, so a killed run leaves no half-made entry: the next run reuses every finished stage
// and remakes the rest. The inputs behind each key are kept in <key>/stage.json.

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

namespace fungraph::bench {

// 128-bit hash (32 hex digits) of `text`; stable across machines and runs.
std::string HashText(const std::string& text);
// Hash of a canonical JSON dump (keys sorted, as nlohmann prints them).
std::string HashJson(const nlohmann::json& j);
// Hash of a file's bytes (kMissingInput if it cannot be read).
std::string HashFile(const std::filesystem::path& path);
// Hash of the running executable: part of every key.
const std::string& CodeId();

struct StageCounts {
  size_t hits = 0, misses = 0;
  double seconds = 0;  // spent making (misses)
};

class StageCache {
 public:
  explicit StageCache(std::filesystem::path root);

  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path Dir(const std::string& stage, const std::string& key) const;
  bool Has(const std::string& stage, const std::string& key) const;

  // Returns the stage's folder: the cached one, or the one `make` fills (called with an empty
  // temporary folder that is renamed into place when `make` returns; removed if it throws).
  // `inputs` is what the key was made of; it is written to stage.json. Counts hits and misses.
  std::filesystem::path GetOrMake(const std::string& stage, const std::string& key,
                                  const nlohmann::json& inputs,
                                  const std::function<void(const std::filesystem::path&)>& make);
  // Records a stage made as a by-product of another (the detections a build used).
  void Commit(const std::string& stage, const std::string& key, const nlohmann::json& inputs,
              const std::function<void(const std::filesystem::path&)>& write);
  void CountHit(const std::string& stage);

  // Removes temporary folders left by processes that no longer run (a killed run).
  size_t RemoveStaleTemporaries() const;

  std::map<std::string, StageCounts> counts() const;

 private:
  void Install(const std::filesystem::path& tmp, const std::filesystem::path& dir);

  std::filesystem::path root_;
  mutable std::mutex mutex_;
  std::map<std::string, StageCounts> counts_;
  std::atomic<uint64_t> next_tmp_{0};
};

}  // namespace fungraph::bench
