// The project's one CPU work queue for coarse jobs (evaluation samples, GT
// export, synthetic rendering); tensor kernels use at::parallel_for.
//
//   parallel_for(num_jobs, worker_threads(opt.threads), [&](size_t job) { ... });
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

namespace dtcl {

/// The thread count a `threads` option asks for: itself when > 0, else
/// (0 = all cores) the number of logical cores, at least 1.
inline int worker_threads(int requested) {
  if (requested > 0) return requested;
  const unsigned cores = std::thread::hardware_concurrency();
  return cores == 0 ? 1 : static_cast<int>(cores);
}

/// Runs fn(state, i) for every i in [0, n) on at most `threads` threads
/// (the caller is one of them; threads <= 1 runs inline), where each thread
/// makes its own `state = make_state()` first. Jobs are handed out in index
/// order; after a job throws no new job starts, and the exception of the
/// lowest failing index is rethrown. Every job below that index had already
/// started, so the error reported does not depend on the thread count.
template <typename MakeState, typename Fn>
void parallel_for_with_state(size_t n, int threads, MakeState&& make_state, Fn&& fn) {
  std::atomic<size_t> next{0};
  std::mutex mu;
  std::exception_ptr error;
  size_t error_index = std::numeric_limits<size_t>::max();
  auto worker = [&] {
    auto state = make_state();
    for (size_t i = next++; i < n; i = next++) {
      try {
        fn(state, i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
        next = n;
      }
    }
  };
  const size_t pool_size = std::min(n, static_cast<size_t>(std::max(threads, 1)));
  std::vector<std::thread> pool;
  for (size_t t = 1; t < pool_size; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// parallel_for_with_state without per-thread state: fn(i).
template <typename Fn>
void parallel_for(size_t n, int threads, Fn&& fn) {
  parallel_for_with_state(
      n, threads, [] { return 0; }, [&](int&, size_t i) { fn(i); });
}

}  // namespace dtcl
