// The one way batches are built ahead of their use: while the model trains
// on one batch, the next is built on a background thread (collation itself
// loads the batch's samples on data.num_workers threads, data/loader/
// collate.h) — where a core is spare beside the model's threads
// (core/threads.h has_spare_core): on a machine without one, a background
// build stalls the model's parallel regions for longer than building the
// batch in line takes, so there get() builds it in line. Training
// (train::MapTask) and data::DataLoader both use it.
//
//   BatchPrefetch<Request> ahead([&](const Request& r) { return build(r); });
//   ahead.prefetch(next);           // starts building `next` in the background
//   data::Batch b = ahead.get(now); // the prefetched batch when it is `now`'s, else built here
#pragma once

#include <functional>
#include <future>
#include <utility>

#include "core/threads.h"
#include "data/batch.h"

namespace dtcl::data {

template <typename Key>
class BatchPrefetch {
 public:
  using Build = std::function<Batch(const Key&)>;
  /// `background`: build prefetched batches on a background thread (by
  /// default where a core is spare, core/threads.h); false: prefetch() does
  /// nothing and get() builds every batch in line.
  explicit BatchPrefetch(Build build, bool background = has_spare_core())
      : build_(std::move(build)), background_(background) {}
  /// Waits for a build in flight (it may read objects its owner destroys next).
  ~BatchPrefetch() { wait(); }
  BatchPrefetch(const BatchPrefetch&) = delete;
  BatchPrefetch& operator=(const BatchPrefetch&) = delete;

  /// Starts building `key`'s batch after the build in flight, if any, ends
  /// (one background build at a time); nothing without a background thread.
  void prefetch(const Key& key) {
    wait();
    if (!background_) return;  // get() builds it in line
    pending_key_ = key;
    pending_ = std::async(std::launch::async, [this, key] { return build_(key); });
  }

  /// `key`'s batch: the prefetched one when it was built for `key`, else
  /// built on this thread. An error of the background build is rethrown here
  /// (also when it was for another key: the data it read is damaged).
  Batch get(const Key& key) {
    if (pending_.valid()) {
      Batch b = pending_.get();
      if (pending_key_ == key) return b;
    }
    return build_(key);
  }

  /// Waits for the build in flight, if any (its batch is kept for get());
  /// call it before changing what the build function reads.
  void wait() {
    if (pending_.valid()) pending_.wait();
  }

 private:
  Build build_;
  bool background_;
  std::future<Batch> pending_;
  Key pending_key_{};
};

}  // namespace dtcl::data
