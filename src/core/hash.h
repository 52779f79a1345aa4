// Stable content hashes (FNV-1a 64) for config, cache and dataset keys.
// Stable across runs, platforms and builds — never std::hash.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace dtcl {

class Hasher {
 public:
  Hasher& update(std::string_view bytes);
  Hasher& update(const void* data, size_t n);
  template <typename T>
  Hasher& update_pod(const T& v) {
    return update(&v, sizeof(T));
  }
  uint64_t digest() const { return h_; }
  /// 16 lowercase hex digits.
  std::string hex() const;

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;  // FNV-1a 64 offset basis
};

/// Hex FNV-1a 64 of a string.
std::string hash_hex(std::string_view bytes);

}  // namespace dtcl
