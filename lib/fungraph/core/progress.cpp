#include "fungraph/core/progress.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include "fungraph/core/logging.h"

namespace fungraph {

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)),
      total_(total),
      enabled_(GetLogLevel() <= LogLevel::kInfo && total > 0),
      interactive_(isatty(STDERR_FILENO) && std::getenv("CI") == nullptr),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() {
  if (enabled_) Print(done_, /*final=*/true);
}

void Progress::Advance(size_t n) {
  const size_t done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another thread is printing; skipping a redraw is fine
  if (interactive_) {
    if (now - last_print_ < std::chrono::milliseconds(100) && done < total_) return;
  } else {
    const bool tenth = (done * 10 / total_) > (last_printed_done_ * 10 / total_);
    if (!tenth && now - last_print_ < std::chrono::seconds(30)) return;
    if (done >= total_) return;  // the destructor prints the final line
  }
  last_print_ = now;
  last_printed_done_ = done;
  Print(done, false);
}

void Progress::Print(size_t done, bool final) {
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  const double fraction = total_ ? static_cast<double>(done) / total_ : 1.0;
  // Time left at the mean rate so far; unknown until something is done.
  const double eta_s = rate > 0 && done < total_ ? (total_ - done) / rate : 0.0;
  char eta[32] = "";
  if (!final && rate > 0 && done < total_) std::snprintf(eta, sizeof eta, " ETA %.0fs", eta_s);
  if (interactive_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu %.1f/s%s%s", label_.c_str(), filled,
                 "##############################", kWidth - filled, "", done, total_, rate, eta,
                 final ? "\n" : "");
    std::fflush(stderr);
  } else {
    std::fprintf(stderr, "[progress] %s %zu/%zu (%.0f%%) %.1f/s %.1fs%s\n", label_.c_str(), done,
                 total_, 100.0 * fraction, rate, elapsed_s, eta);
  }
}

}  // namespace fungraph
