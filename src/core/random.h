// The project's random helpers: one shuffle whose order is the same on every
// standard library (std::shuffle's algorithm is unspecified).
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace dtcl {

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
