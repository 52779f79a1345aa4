#include "predict/stream_order.h"

#include <algorithm>
#include <numeric>
#include <unordered_map>

namespace dtcl::predict {

std::vector<size_t> stream_order(const std::vector<StreamKey>& keys) {
  // A scene's rank: the position of its first sample, so scenes keep the
  // dataset's order however their frames are interleaved.
  std::unordered_map<std::string, size_t> scene_rank;
  std::vector<size_t> rank(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    rank[i] = scene_rank.emplace(keys[i].scene, scene_rank.size()).first->second;
  }
  std::vector<size_t> order(keys.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (rank[a] != rank[b]) return rank[a] < rank[b];
    return keys[a].timestamp_us < keys[b].timestamp_us;
  });
  return order;
}

}  // namespace dtcl::predict
