#include "train/heartbeat.h"

#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <cstdio>

#include "core/error.h"

namespace dtcl::train {

struct Heartbeat::StoreHandle {
  c10::intrusive_ptr<c10d::TCPStore> store;
};

namespace {
std::string key_of(int rank) { return "dtcl/heartbeat/" + std::to_string(rank); }
}  // namespace

Heartbeat::Heartbeat(const std::string& addr, int port, int rank, int world_size,
                     std::chrono::milliseconds period, std::chrono::milliseconds timeout)
    : rank_(rank),
      world_size_(world_size),
      period_(period),
      last_value_(static_cast<size_t>(world_size), -1),
      last_change_(static_cast<size_t>(world_size), Clock::now()),
      store_(std::make_unique<StoreHandle>()) {
  c10d::TCPStoreOptions so;
  so.port = static_cast<uint16_t>(port);
  so.isServer = false;
  so.waitWorkers = false;
  so.timeout = timeout;
  try {
    store_->store = c10::make_intrusive<c10d::TCPStore>(addr, so);
  } catch (const std::exception& e) {
    DTCL_FAIL(ErrorKind::kRuntime, "distributed", "rank ", rank, " cannot reach the store at ",
              addr, ":", port, " for its heartbeat: ", e.what());
  }
  thread_ = std::thread([this] { run(); });
}

Heartbeat::~Heartbeat() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void Heartbeat::run() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    lock.unlock();
    std::vector<int64_t> values(static_cast<size_t>(world_size_), -1);
    bool ok = true;
    try {
      store_->store->add(key_of(rank_), 1);
      for (int r = 0; r < world_size_; ++r) {
        if (r != rank_) values[static_cast<size_t>(r)] = store_->store->add(key_of(r), 0);
      }
    } catch (const std::exception&) {
      ok = false;  // the store's host (rank 0) is gone
    }
    lock.lock();
    if (!ok) {
      store_lost_ = true;
      return;
    }
    const auto now = Clock::now();
    for (size_t r = 0; r < values.size(); ++r) {
      if (values[r] != last_value_[r]) {
        last_value_[r] = values[r];
        last_change_[r] = now;
      }
    }
    cv_.wait_for(lock, period_, [this] { return stop_; });
  }
}

std::vector<int> Heartbeat::silent_ranks(Clock::time_point since) {
  // A live peer beats at least twice in the three periods after `since`; a
  // dead one at most once (a beat in flight when it died).
  const auto until = since + 3 * period_;
  std::this_thread::sleep_until(until);
  std::lock_guard<std::mutex> lock(mu_);
  if (store_lost_) return rank_ == 0 ? std::vector<int>{} : std::vector<int>{0};
  std::vector<int> silent;
  for (int r = 0; r < world_size_; ++r) {
    if (r != rank_ && last_change_[static_cast<size_t>(r)] <= since + period_) silent.push_back(r);
  }
  return silent;
}

std::string Heartbeat::describe_silent(Clock::time_point since) {
  const std::vector<int> silent = silent_ranks(since);
  bool lost = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    lost = store_lost_;
  }
  if (lost && rank_ != 0)
    return "rank 0, which hosts the rendezvous store, is unreachable (it died)";
  if (silent.empty()) return "";
  std::string ranks;
  for (size_t k = 0; k < silent.size(); ++k) {
    ranks += (k ? ", " : "") + std::to_string(silent[k]);
  }
  char secs[32];
  std::snprintf(secs, sizeof(secs), "%.1f", std::chrono::duration<double>(2 * period_).count());
  return std::string(silent.size() > 1 ? "ranks " : "rank ") + ranks +
         " stopped responding (no heartbeat for " + secs + " s after the failure; " +
         (silent.size() > 1 ? "they died or hang" : "it died or hangs") + ")";
}

}  // namespace dtcl::train
