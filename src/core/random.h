// The project's random helpers: one shuffle whose order is the same on every
// standard library (std::shuffle's algorithm is unspecified), and the seed
// mixer that turns (seed, epoch, sample, slot) into generator seeds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace dtcl {

/// splitmix64 of a + golden-ratio · (b + 1): decorrelates (seed, epoch,
/// sample, slot) into generator seeds.
inline uint64_t mix_seed(uint64_t a, uint64_t b) {
  uint64_t z = a + 0x9E3779B97F4A7C15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Fisher–Yates over mt19937_64 draws: for i = n-1 .. 1, swap element i
/// with element rng() % (i + 1). The order depends only on the generator's
/// state.
template <typename It>
void shuffle(It first, It last, std::mt19937_64& rng) {
  for (auto i = static_cast<uint64_t>(last - first); i > 1; --i) {
    std::swap(first[static_cast<std::ptrdiff_t>(i - 1)],
              first[static_cast<std::ptrdiff_t>(rng() % i)]);
  }
}

template <typename T>
void shuffle(std::vector<T>& v, std::mt19937_64& rng) {
  shuffle(v.begin(), v.end(), rng);
}

}  // namespace dtcl
