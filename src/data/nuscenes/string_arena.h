// Append-only character storage for many short strings (table tokens and
// file names): one allocation per 1 MiB block instead of one per string.
// The views it returns stay valid for the arena's lifetime, moves included.
//
//   StringArena a;
//   std::string_view t = a.add(json_token);   // copy owned by `a`
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

namespace dtcl::data::nusc {

class StringArena {
 public:
  StringArena() = default;
  StringArena(StringArena&&) noexcept = default;
  StringArena& operator=(StringArena&&) noexcept = default;
  StringArena(const StringArena&) = delete;
  StringArena& operator=(const StringArena&) = delete;

  /// Copies `s` into the arena and returns the copy.
  std::string_view add(std::string_view s);
  /// Bytes held in blocks (for memory accounting).
  size_t capacity_bytes() const { return held_; }

 private:
  static constexpr size_t kBlock = size_t{1} << 20;
  std::vector<std::unique_ptr<char[]>> blocks_;
  char* cur_ = nullptr;
  size_t left_ = 0, held_ = 0;
};

}  // namespace dtcl::data::nusc
