#include "train/shard_layout.h"

#include <random>

#include "core/error.h"
#include "core/random.h"

namespace dtcl::train {
namespace {

/// The sample order of one epoch: dtcl::shuffle of 0..n-1, seeded by
/// (seed, epoch).
std::vector<int64_t> epoch_permutation(int64_t n, int64_t seed, int64_t epoch) {
  std::vector<int64_t> perm(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = i;
  std::mt19937_64 rng(static_cast<uint64_t>(seed) * 0x9E3779B97F4A7C15ull +
                      static_cast<uint64_t>(epoch) + 1);
  shuffle(perm, rng);
  return perm;
}

}  // namespace

void ShardLayout::check() const {
  DTCL_CHECK(iters_per_epoch() >= 1, ErrorKind::kConfig, "data.batch_size",
             "the training split has ", num_samples, " samples, fewer than one effective batch of ",
             samples_per_step(), " (world size ", world_size, " x batch ", batch_size,
             " x accumulate ", accumulate, ")");
}

std::vector<int64_t> ShardLayout::indices(int64_t iter, int micro, int rank) const {
  check();
  const int64_t ipe = iters_per_epoch();
  DTCL_CHECK(micro >= 0 && micro < accumulate && rank >= 0 && rank < world_size,
             ErrorKind::kRuntime, "train", "shard of forward ", micro, " on rank ", rank,
             " asked of a layout with ", accumulate, " forwards and ", world_size, " ranks");
  const auto perm = epoch_permutation(num_samples, seed, iter / ipe);
  const int64_t start = (iter % ipe) * samples_per_step() +
                        static_cast<int64_t>(micro) * world_size * batch_size +
                        static_cast<int64_t>(rank) * batch_size;
  return std::vector<int64_t>(perm.begin() + start, perm.begin() + start + batch_size);
}

}  // namespace dtcl::train
