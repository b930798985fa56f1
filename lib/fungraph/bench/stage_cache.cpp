#include "fungraph/bench/stage_cache.h"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <vector>

#include "fungraph/core/error.h"
#include "fungraph/io/files.h"

namespace fs = std::filesystem;

namespace fungraph::bench {
namespace {

constexpr const char* kStageFile = "stage.json";
constexpr const char* kTmpMarker = ".tmp-";

// Two independent 64-bit FNV-1a streams (different offset bases, the second over a byte
// transform) give 128 bits: ample for a cache of a few thousand entries.
struct Hasher {
  uint64_t a = 0xcbf29ce484222325ULL, b = 0x84222325cbf29ce4ULL;
  void Add(const char* data, size_t n) {
    for (size_t i = 0; i < n; ++i) {
      const auto c = static_cast<unsigned char>(data[i]);
      a = (a ^ c) * 0x100000001b3ULL;
      b = (b ^ static_cast<unsigned char>(c * 31u + 7u)) * 0x100000001b3ULL;
      b ^= b >> 29;
    }
  }
  std::string Hex() const {
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(a),
                  static_cast<unsigned long long>(b));
    return buf;
  }
};

bool ProcessAlive(long pid) {
  return pid > 0 && (kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
}

}  // namespace

std::string HashText(const std::string& text) {
  Hasher h;
  h.Add(text.data(), text.size());
  return h.Hex();
}

std::string HashJson(const nlohmann::json& j) { return HashText(j.dump()); }

std::string HashFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowMissingInput(path, "cannot read the file to hash it");
  Hasher h;
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h.Add(buf.data(), static_cast<size_t>(in.gcount()));
  }
  return h.Hex();
}

const std::string& CodeId() {
  static const std::string id = [] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string("unknown") : HashFile(exe);
  }();
  return id;
}

StageCache::StageCache(fs::path root) : root_(std::move(root)) {}

fs::path StageCache::Dir(const std::string& stage, const std::string& key) const {
  return root_ / stage / key;
}

bool StageCache::Has(const std::string& stage, const std::string& key) const {
  return fs::is_regular_file(Dir(stage, key) / kStageFile);
}

void StageCache::Install(const fs::path& tmp, const fs::path& dir) {
  std::error_code ec;
  fs::rename(tmp, dir, ec);
  if (ec) {
    // Another process (a shard) finished the same stage first: keep its copy.
    if (fs::is_regular_file(dir / kStageFile)) {
      fs::remove_all(tmp, ec);
      return;
    }
    throw Error(ErrorKind::kOutput, dir.string(), "cannot move the finished stage into the cache",
                ec.message());
  }
}

fs::path StageCache::GetOrMake(const std::string& stage, const std::string& key,
                               const nlohmann::json& inputs,
                               const std::function<void(const fs::path&)>& make) {
  const fs::path dir = Dir(stage, key);
  if (Has(stage, key)) {
    CountHit(stage);
    return dir;
  }
  const auto t0 = std::chrono::steady_clock::now();
  Commit(stage, key, inputs, make);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard<std::mutex> lock(mutex_);
  counts_[stage].seconds += s;
  return dir;
}

void StageCache::Commit(const std::string& stage, const std::string& key,
                        const nlohmann::json& inputs,
                        const std::function<void(const fs::path&)>& write) {
  const fs::path dir = Dir(stage, key);
  fs::create_directories(dir.parent_path());
  const fs::path tmp = dir.parent_path() / (key + kTmpMarker + std::to_string(getpid()) + "-" +
                                            std::to_string(next_tmp_++));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  try {
    write(tmp);
    nlohmann::json record = {{"stage", stage}, {"key", key}, {"inputs", inputs}};
    io::WriteJsonAtomically(tmp / kStageFile, record);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  Install(tmp, dir);
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_[stage].misses;
}

void StageCache::CountHit(const std::string& stage) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_[stage].hits;
}

size_t StageCache::RemoveStaleTemporaries() const {
  size_t removed = 0;
  if (!fs::is_directory(root_)) return 0;
  for (const auto& stage : fs::directory_iterator(root_)) {
    if (!stage.is_directory()) continue;
    for (const auto& e : fs::directory_iterator(stage.path())) {
      const std::string name = e.path().filename().string();
      const auto at = name.find(kTmpMarker);
      if (at == std::string::npos) continue;
      const std::string rest = name.substr(at + std::string(kTmpMarker).size());
      const long pid = std::strtol(rest.c_str(), nullptr, 10);
      if (ProcessAlive(pid)) continue;
      std::error_code ec;
      fs::remove_all(e.path(), ec);
      if (!ec) ++removed;
    }
  }
  return removed;
}

std::map<std::string, StageCounts> StageCache::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

}  // namespace fungraph::bench
