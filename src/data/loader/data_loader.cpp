#include "data/loader/data_loader.h"

#include <algorithm>
#include <numeric>
#include <random>

#include "core/error.h"
#include "core/random.h"
#include "data/loader/collate.h"
#include "data/loader/load_batch.h"

namespace dtcl::data {

LoaderOptions LoaderOptions::from_config(const DataConfig& cfg, bool training) {
  LoaderOptions o;
  o.batch_size = cfg.batch_size;
  o.shuffle = training;
  o.training = training;
  o.skip_empty_gt = training;
  return o;
}

DataLoader::DataLoader(std::shared_ptr<const Dataset> dataset, const DataConfig& cfg,
                       LoaderOptions opt)
    : ds_(std::move(dataset)),
      cfg_(cfg),
      opt_(opt),
      ahead_([this](const Key& key) { return build(key); }) {
  DTCL_CHECK(opt_.batch_size >= 1, ErrorKind::kConfig, "data.batch_size", "must be >= 1, got ",
             opt_.batch_size);
  DTCL_CHECK(opt_.world_size >= 1 && opt_.rank >= 0 && opt_.rank < opt_.world_size,
             ErrorKind::kConfig, "rank", "expected 0 <= rank < world_size, got rank ", opt_.rank,
             " of ", opt_.world_size);
  start_epoch(0);
}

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

void DataLoader::start_epoch(int64_t epoch) {
  ahead_.wait();  // the build in flight reads order_
  epoch_ = epoch;
  order_ = shard_indices(epoch);
  epoch_seed_ = epoch_seed(opt_.seed, epoch);
  const int64_t n = static_cast<int64_t>(order_.size()), B = opt_.batch_size;
  num_batches_ = opt_.drop_last ? n / B : (n + B - 1) / B;
  next_out_ = 0;
  if (num_batches_ > 0) ahead_.prefetch({epoch_, 0});
}

Batch DataLoader::build(const Key& key) {
  const size_t b0 = static_cast<size_t>(key.second * opt_.batch_size);
  const size_t b1 = std::min(order_.size(), b0 + static_cast<size_t>(opt_.batch_size));
  LoadOptions lo;
  lo.training = opt_.training;
  lo.epoch_seed = epoch_seed_;
  lo.skip_action = SkipAction::kDrop;
  lo.skip_empty_gt = opt_.skip_empty_gt;
  LoadedBatch lb = load_batch(*ds_,
                              std::vector<size_t>(order_.begin() + static_cast<std::ptrdiff_t>(b0),
                                                  order_.begin() + static_cast<std::ptrdiff_t>(b1)),
                              cfg_, lo);
  skipped_ += lb.skipped;
  return std::move(lb.batch);
}

bool DataLoader::next(Batch& out) {
  while (next_out_ < num_batches_) {
    const Key key{epoch_, next_out_++};
    Batch b = ahead_.get(key);
    if (next_out_ < num_batches_) ahead_.prefetch({epoch_, next_out_});
    if (b.batch_size() == 0) continue;  // every sample of the batch was dropped
    out = std::move(b);
    return true;
  }
  return false;
}

}  // namespace dtcl::data
