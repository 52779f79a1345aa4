// Token → row index of one nuScenes table: an open-addressing hash table
// over string views (the characters stay owned by the caller, e.g. a
// StringArena or the row structs), 24 bytes per entry plus 8 per slot (the
// slot keeps the hash, so a probe touches one cache line), no per-token
// allocation. Tokens of any length (nuScenes' 32 hex digits,
// Lyft's 64).
//
//   TokenIndex ix;
//   ix.reserve(rows.size());
//   ix.insert(rows[i].token, i);        // false if the token was already there
//   uint32_t r = ix.find("ab12…");      // kNone if absent
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

namespace dtcl::data::nusc {

/// "No row": an absent token, an empty link or a dangling reference.
constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

class TokenIndex {
 public:
  /// Room for `n` tokens without rehashing.
  void reserve(size_t n);
  /// Maps `token` → `row` unless `token` is present (the first row wins);
  /// returns whether it was added. `token` must outlive the index.
  bool insert(std::string_view token, uint32_t row);
  /// The row of `token`, or kNone.
  uint32_t find(std::string_view token) const;
  size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::string_view token;
    uint32_t row;
  };
  static uint32_t hash(std::string_view s);
  void rehash(size_t slots);
  std::vector<Entry> entries_;
  /// (hash << 32) | (entry + 1); 0 = empty; the size is a power of two.
  std::vector<uint64_t> slots_;
};

}  // namespace dtcl::data::nusc
