// core/parallel_for.h and core/random.h: every job runs once, the error
// reported is the lowest failing job's whatever the thread count, and the
// shuffle's order is pinned (it decides every epoch's sample order, so a
// change would silently change every training run).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>

#include "core/parallel_for.h"
#include "core/random.h"

namespace dtcl {
namespace {

TEST(ParallelFor, RunsEveryJobOnceOnAnyThreadCount) {
  for (int threads : {0, 1, 2, 5, 64}) {
    std::vector<std::atomic<int>> runs(37);
    parallel_for(runs.size(), worker_threads(threads), [&](size_t i) { runs[i]++; });
    for (size_t i = 0; i < runs.size(); ++i)
      EXPECT_EQ(runs[i].load(), 1) << "job " << i << ", threads " << threads;
  }
  parallel_for(0, 4, [](size_t) { FAIL() << "no job for n = 0"; });
}

TEST(ParallelFor, RethrowsTheLowestFailingJobsError) {
  for (int threads : {1, 2, 4}) {
    try {
      parallel_for(100, threads, [](size_t i) {
        if (i % 10 == 7) throw std::runtime_error("job " + std::to_string(i));
      });
      FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "job 7") << "threads " << threads;
    }
  }
}

TEST(ParallelFor, EachThreadMakesItsOwnState) {
  std::atomic<int> states{0};
  std::vector<int> owner(50, -1);
  parallel_for_with_state(
      owner.size(), 3, [&] { return states++; }, [&](int& id, size_t i) { owner[i] = id; });
  EXPECT_GE(states.load(), 1);
  EXPECT_LE(states.load(), 3);
  for (int id : owner) EXPECT_TRUE(id >= 0 && id < states.load());
}

TEST(WorkerThreads, ZeroMeansAllCores) {
  EXPECT_EQ(worker_threads(3), 3);
  EXPECT_EQ(worker_threads(0), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  EXPECT_EQ(worker_threads(-1), worker_threads(0));
}

TEST(Shuffle, IsAPermutationWithAPinnedOrder) {
  std::vector<int> v(10);
  std::iota(v.begin(), v.end(), 0);
  std::mt19937_64 rng(42);
  shuffle(v, rng);
  std::vector<int> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(sorted[static_cast<size_t>(i)], i);
  // The same draws by hand: for i = 9 .. 1, swap v[i] with v[rng() % (i + 1)].
  std::vector<int> expect(10);
  std::iota(expect.begin(), expect.end(), 0);
  std::mt19937_64 ref(42);
  for (int i = 9; i > 0; --i) {
    std::swap(expect[static_cast<size_t>(i)],
              expect[static_cast<size_t>(ref() % static_cast<uint64_t>(i + 1))]);
  }
  EXPECT_EQ(v, expect);
  EXPECT_EQ(v, (std::vector<int>{1, 7, 9, 0, 3, 8, 4, 2, 5, 6}));  // libstdc++ and libc++ alike
  // One element or none: no draw is consumed.
  std::vector<int> one{5};
  std::mt19937_64 a(1), b(1);
  shuffle(one, a);
  EXPECT_EQ(a(), b());
}

}  // namespace
}  // namespace dtcl
