#pragma once
// Progress for long loops. In a terminal it redraws one bar line; elsewhere (CI logs, pipes) it
// prints a plain line at most every 10 % or every 30 s, so logs stay short. Thread-safe: TBB
// bodies call Advance() concurrently.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace fungraph {

class Progress {
 public:
  // `total` items; `label` such as "frames". Silent when the log level is above info.
  Progress(std::string label, size_t total);
  ~Progress();  // prints the final line
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Advance(size_t n = 1);
  size_t done() const { return done_; }

 private:
  void Print(size_t done, bool final);

  std::string label_;
  size_t total_;
  std::atomic<size_t> done_{0};
  bool enabled_;
  bool interactive_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_print_;
  size_t last_printed_done_ = 0;
};

}  // namespace fungraph
