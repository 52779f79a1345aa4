#include "data/nuscenes/token_index.h"

#include <functional>

namespace dtcl::data::nusc {

uint32_t TokenIndex::hash(std::string_view s) {
  const size_t h = std::hash<std::string_view>{}(s);
  return static_cast<uint32_t>(h ^ (h >> 32));
}

void TokenIndex::reserve(size_t n) {
  entries_.reserve(n);
  size_t slots = 16;
  while (slots * 2 < n * 3) slots *= 2;  // load factor <= 2/3
  if (slots > slots_.size()) rehash(slots);
}

void TokenIndex::rehash(size_t slots) {
  std::vector<uint64_t> old(slots, 0);
  old.swap(slots_);
  const size_t mask = slots - 1;
  for (const uint64_t s : old) {
    if (s == 0) continue;
    size_t i = (s >> 32) & mask;
    while (slots_[i] != 0) i = (i + 1) & mask;
    slots_[i] = s;
  }
}

bool TokenIndex::insert(std::string_view token, uint32_t row) {
  if ((entries_.size() + 1) * 3 > slots_.size() * 2)
    rehash(slots_.empty() ? 16 : slots_.size() * 2);
  const uint64_t h = hash(token);
  const size_t mask = slots_.size() - 1;
  size_t i = h & mask;
  for (; slots_[i] != 0; i = (i + 1) & mask)
    if ((slots_[i] >> 32) == h && entries_[(slots_[i] & 0xffffffffu) - 1].token == token)
      return false;
  entries_.push_back({token, row});
  slots_[i] = (h << 32) | entries_.size();
  return true;
}

uint32_t TokenIndex::find(std::string_view token) const {
  if (slots_.empty()) return kNone;
  const uint64_t h = hash(token);
  const size_t mask = slots_.size() - 1;
  for (size_t i = h & mask; slots_[i] != 0; i = (i + 1) & mask) {
    if ((slots_[i] >> 32) != h) continue;
    const Entry& e = entries_[(slots_[i] & 0xffffffffu) - 1];
    if (e.token == token) return e.row;
  }
  return kNone;
}

}  // namespace dtcl::data::nusc
