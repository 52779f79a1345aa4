#include "data/loader/data_loader.h"

#include <algorithm>
#include <numeric>

#include "core/error.h"
#include "core/random.h"

namespace dtcl::data {

LoaderOptions LoaderOptions::from_config(const DataConfig& cfg, bool training) {
  LoaderOptions o;
  o.batch_size = cfg.batch_size;
  o.num_workers = cfg.num_workers;
  o.shuffle = training;
  o.training = training;
  o.skip_empty_gt = training;
  return o;
}

DataLoader::DataLoader(std::shared_ptr<const Dataset> dataset, const DataConfig& cfg,
                       LoaderOptions opt)
    : ds_(std::move(dataset)), cfg_(cfg), opt_(opt) {
  DTCL_CHECK(opt_.batch_size >= 1, ErrorKind::kConfig, "data.batch_size", "must be >= 1, got ",
             opt_.batch_size);
  DTCL_CHECK(opt_.world_size >= 1 && opt_.rank >= 0 && opt_.rank < opt_.world_size,
             ErrorKind::kConfig, "rank", "expected 0 <= rank < world_size, got rank ", opt_.rank,
             " of ", opt_.world_size);
  start_epoch(0);
}

DataLoader::~DataLoader() { stop(); }

std::vector<size_t> DataLoader::shard_indices(int64_t epoch) const {
  const size_t n = ds_->size();
  std::vector<size_t> idx(n);
  std::iota(idx.begin(), idx.end(), size_t{0});
  if (opt_.shuffle) {
    std::mt19937_64 rng(mix_seed(opt_.seed, static_cast<uint64_t>(epoch)));
    shuffle(idx, rng);
  }
  const size_t w = static_cast<size_t>(opt_.world_size);
  std::vector<size_t> shard;
  if (n == 0) return shard;
  const size_t total = (n + w - 1) / w * w;
  for (size_t i = static_cast<size_t>(opt_.rank); i < total; i += w) shard.push_back(idx[i % n]);
  return shard;
}

int64_t DataLoader::batches_per_epoch() const { return num_batches_; }

void DataLoader::stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_space_.notify_all();
  cv_ready_.notify_all();
  for (std::thread& t : workers_) t.join();
  workers_.clear();
  stopping_ = false;
}

void DataLoader::start_epoch(int64_t epoch) {
  stop();
  order_ = shard_indices(epoch);
  epoch_seed_ = epoch_seed(opt_.seed, epoch);
  const int64_t n = static_cast<int64_t>(order_.size()), B = opt_.batch_size;
  num_batches_ = opt_.drop_last ? n / B : (n + B - 1) / B;
  next_out_ = 0;
  next_task_ = 0;
  ready_.clear();
  for (int i = 0; i < opt_.num_workers; ++i) workers_.emplace_back([this] { worker(); });
}

DataLoader::Result DataLoader::build(int64_t batch_index) {
  Result r;
  try {
    const size_t b0 = static_cast<size_t>(batch_index * opt_.batch_size);
    const size_t b1 = std::min(order_.size(), b0 + static_cast<size_t>(opt_.batch_size));
    std::vector<Sample> samples;
    std::vector<size_t> ids;
    for (size_t i = b0; i < b1; ++i) {
      try {
        Sample s = ds_->sample(order_[i]);
        if (opt_.skip_empty_gt && s.gt.empty()) {
          ++skipped_;
          continue;
        }
        samples.push_back(std::move(s));
        ids.push_back(order_[i]);
      } catch (const Error&) {
        if (!cfg_.skip_bad_samples) throw;
        ++skipped_;
      }
    }
    if (samples.empty()) {
      r.done = true;  // nothing left of this batch
      return r;
    }
    try {
      r.batch = collate(samples, ids, cfg_, opt_.training, epoch_seed_);
    } catch (const Error&) {
      if (!cfg_.skip_bad_samples) throw;
      // Find the bad samples one by one and keep the rest.
      std::vector<Sample> good;
      std::vector<size_t> good_ids;
      for (size_t i = 0; i < samples.size(); ++i) {
        try {
          collate({samples[i]}, {ids[i]}, cfg_, opt_.training, epoch_seed_);
          good.push_back(samples[i]);
          good_ids.push_back(ids[i]);
        } catch (const Error&) {
          ++skipped_;
        }
      }
      if (good.empty()) {
        r.done = true;
        return r;
      }
      r.batch = collate(good, good_ids, cfg_, opt_.training, epoch_seed_);
    }
  } catch (...) {
    r.error = std::current_exception();
  }
  return r;
}

void DataLoader::worker() {
  for (;;) {
    int64_t t;
    {
      std::unique_lock<std::mutex> lock(mu_);
      t = next_task_;
      cv_space_.wait(lock, [&] {
        return stopping_ || t >= num_batches_ || t < next_out_ + opt_.prefetch_batches;
      });
      if (stopping_ || t >= num_batches_) return;
      t = next_task_++;
      if (t >= num_batches_) return;
    }
    Result r = build(t);
    {
      std::lock_guard<std::mutex> lock(mu_);
      ready_[t] = std::move(r);
    }
    cv_ready_.notify_all();
  }
}

bool DataLoader::next(Batch& out) {
  for (;;) {
    if (next_out_ >= num_batches_) return false;
    Result r;
    if (workers_.empty()) {
      r = build(next_out_);
    } else {
      std::unique_lock<std::mutex> lock(mu_);
      cv_ready_.wait(lock, [&] { return ready_.count(next_out_) > 0; });
      r = std::move(ready_[next_out_]);
      ready_.erase(next_out_);
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++next_out_;
    }
    cv_space_.notify_all();
    if (r.error) std::rethrow_exception(r.error);
    if (r.done) continue;
    out = std::move(r.batch);
    return true;
  }
}

}  // namespace dtcl::data
