#include "data/nuscenes/string_arena.h"

#include <cstring>

namespace dtcl::data::nusc {

std::string_view StringArena::add(std::string_view s) {
  if (s.empty()) return {};
  if (s.size() > left_) {
    const size_t n = s.size() > kBlock / 4 ? s.size() : kBlock;
    blocks_.emplace_back(new char[n]);  // not zero-filled: every byte handed out is written
    held_ += n;
    if (n != kBlock) {  // a long string gets a block of its own; the current one stays open
      std::memcpy(blocks_.back().get(), s.data(), s.size());
      return {blocks_.back().get(), s.size()};
    }
    cur_ = blocks_.back().get();
    left_ = n;
  }
  std::memcpy(cur_, s.data(), s.size());
  const std::string_view out(cur_, s.size());
  cur_ += s.size();
  left_ -= s.size();
  return out;
}

}  // namespace dtcl::data::nusc
