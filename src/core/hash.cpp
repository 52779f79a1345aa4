#include "core/hash.h"

#include <cstdio>

namespace dtcl {

Hasher& Hasher::update(const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    h_ ^= p[i];
    h_ *= 0x100000001b3ull;  // FNV-1a 64 prime
  }
  return *this;
}

Hasher& Hasher::update(std::string_view bytes) { return update(bytes.data(), bytes.size()); }

std::string Hasher::hex() const {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h_));
  return buf;
}

std::string hash_hex(std::string_view bytes) { return Hasher().update(bytes).hex(); }

}  // namespace dtcl
