// Deterministic randomness and tokens for the synthetic world.
//
// Every random draw of the generator comes from a SynthRng seeded by a hash
// of (dataset seed, what is drawn, indices), never from a shared stream, so
// the output is identical for a seed whatever the number of threads.
//
//   SynthRng r(mix(seed, 7, scene));
//   double v = r.uniform(5.0, 12.0);
//   std::string t = token32(mix(seed, 1, scene));   // 32 lowercase hex
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

namespace dtcl::synth {

/// SplitMix64 finaliser: a bijective 64-bit mix.
inline uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Hash of a sequence of integers (order matters).
template <typename... Ts>
uint64_t mix(uint64_t first, Ts... rest) {
  uint64_t h = mix64(first);
  ((h = mix64(h ^ mix64(static_cast<uint64_t>(rest) + 0x632be59bd9b4e019ULL))), ...);
  return h;
}

/// A small deterministic generator (SplitMix64 stream).
class SynthRng {
 public:
  explicit SynthRng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi].
  int integer(int lo, int hi) {
    return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1));
  }
  bool chance(double p) { return uniform() < p; }
  /// Standard normal (Box–Muller).
  double normal() {
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t state_;
};

/// A 32-hex-digit token (nuScenes table style) from a hash.
inline std::string token32(uint64_t h) {
  static const char* kHex = "0123456789abcdef";
  std::string s(32, '0');
  uint64_t a = mix64(h), b = mix64(h ^ 0xa5a5a5a5a5a5a5a5ULL);
  for (int i = 0; i < 16; ++i) {
    s[i] = kHex[(a >> (60 - 4 * i)) & 15];
    s[16 + i] = kHex[(b >> (60 - 4 * i)) & 15];
  }
  return s;
}

/// A hyphenated UUID-style token (map-expansion style) from a hash.
inline std::string token_uuid(uint64_t h) {
  const std::string t = token32(h);
  return t.substr(0, 8) + "-" + t.substr(8, 4) + "-" + t.substr(12, 4) + "-" + t.substr(16, 4) +
         "-" + t.substr(20, 12);
}

}  // namespace dtcl::synth
