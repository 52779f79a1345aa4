// A console progress bar with rate and ETA for long work.
//
//   dtcl::Progress bar("prepare", total);
//   for (...) { work(); bar.advance(); }
//   bar.finish();
//
// Draws to stderr at most every 200 ms, only when logging is verbose and
// stderr is a terminal (or DTCL_PROGRESS=1); otherwise prints a summary line
// on finish(). Thread-safe: advance() may be called from worker threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace dtcl {

class Progress {
 public:
  Progress(std::string label, int64_t total, std::string unit = "it");
  ~Progress();

  void advance(int64_t n = 1);
  /// Free text drawn after the counters (e.g. loss terms).
  void set_postfix(const std::string& text);
  /// Draws the final state and a newline; called by the destructor if needed.
  void finish();

  double elapsed_seconds() const;
  int64_t done() const { return done_.load(); }

 private:
  void draw(bool final);

  std::string label_;
  std::string unit_;
  int64_t total_;
  std::atomic<int64_t> done_{0};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
  std::string postfix_;
  bool interactive_;
  bool finished_ = false;
};

/// "1h02m", "3m05s", "12.3s".
std::string format_duration(double seconds);

}  // namespace dtcl
