// Wall-clock timing on the monotonic clock, in seconds.
//
//   Stopwatch sw;                   // starts now
//   work();
//   double s = sw.seconds();        // seconds since the start
//   double lap = sw.lap();          // seconds since the start or the last lap; restarts
#pragma once

#include <chrono>

namespace dtcl {

class Stopwatch {
 public:
  using Clock = std::chrono::steady_clock;

  Stopwatch() : start_(Clock::now()) {}

  /// Seconds since construction or the last lap().
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  /// Returns seconds() and restarts.
  double lap() {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - start_).count();
    start_ = now;
    return s;
  }

 private:
  Clock::time_point start_;
};

}  // namespace dtcl
