// Row iteration over a nuScenes table file (a JSON array of flat objects)
// with simdjson On-Demand, whole-file or streamed in blocks. Internal to
// src/data/nuscenes (nuscenes_db.cpp).
//
//   for_each_row(parser, text, path,
//                [&](std::string_view key, value v) { … },   // every field of a row
//                [&] { … });                                   // after each row
//   if (!for_each_row_streamed(path, 32 << 20, on_field, on_row_end)) { reset; whole file }
#pragma once

#include <simdjson.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>

#include "core/error.h"
#include "data/map/json_fields.h"

namespace dtcl::data::nusc {

template <class OnField, class OnRowEnd>
void for_each_row(simdjson::ondemand::parser& parser, simdjson::padded_string_view text,
                  const std::string& path, OnField&& on_field, OnRowEnd&& on_row_end) {
  namespace json = dtcl::data::json;
  simdjson::ondemand::document doc = json::take(parser.iterate(text), path, "document");
  simdjson::ondemand::array rows = json::take(doc.get_array(), path, "expected an array of rows");
  for (auto row : rows) {
    simdjson::ondemand::object obj = json::take(row.get_object(), path, "row");
    for (auto field : obj) {
      std::string_view key = json::take(field.unescaped_key(), path, "key");
      on_field(key, json::take(field.value(), path, key));
    }
    on_row_end();
  }
}

/// The rows of `path` read in blocks of about `block` bytes, each block cut
/// after its last `}` + `,` and parsed as an array of its own, so memory
/// stays at a few blocks whatever the file size (fields' string views are
/// valid until on_row_end returns). Returns false, possibly after some
/// rows, when the file is not split that way (no leading `[`, a cut inside
/// a string or a nested object, malformed JSON, or an error thrown by the
/// callbacks): the caller then discards the rows and reads the whole file,
/// which reports the error a whole-file parse gives.
template <class OnField, class OnRowEnd>
bool for_each_row_streamed(const std::string& path, size_t block, OnField&& on_field,
                           OnRowEnd&& on_row_end) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return false;
  // A table smaller than a block is read with a buffer of its own size
  // (the fixtures' and v1.0-mini's tables are kilobytes, a block 32 MB).
  if (std::fseek(f.get(), 0, SEEK_END) == 0) {
    const long size = std::ftell(f.get());
    if (size >= 0 && static_cast<size_t>(size) < block) block = static_cast<size_t>(size) + 1;
    std::rewind(f.get());
  }
  auto space = [](char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; };
  // buf[0] is room for a '['; the unparsed text is d[0, len). Not zero-filled.
  size_t cap = 1 + 2 * block + simdjson::SIMDJSON_PADDING, len = 0;
  std::unique_ptr<char[]> buf(new char[cap]);
  simdjson::ondemand::parser parser;
  bool started = false, eof = false;
  try {
    while (!eof) {
      if (1 + len + block + simdjson::SIMDJSON_PADDING > cap) {  // a row longer than a block
        const size_t grown = 1 + len + 2 * block + simdjson::SIMDJSON_PADDING;
        std::unique_ptr<char[]> b(new char[grown]);
        std::memcpy(b.get(), buf.get(), 1 + len);
        buf.swap(b);
        cap = grown;
      }
      char* const d = buf.get() + 1;
      const size_t got = std::fread(d + len, 1, block, f.get());
      len += got;
      eof = got < block;
      size_t from = 0;
      if (!started) {
        while (from < len && space(d[from])) ++from;
        if (from == len && !eof) {
          len = 0;
          continue;
        }
        if (from == len || d[from] != '[') return false;
        ++from;
        started = true;
      }
      size_t cut = len, rest = len;  // at the end: everything, the closing ']' included
      if (!eof) {
        cut = std::string::npos;
        for (size_t i = len; i-- > from;) {
          if (d[i] != ',') continue;
          size_t j = i;
          while (j > from && space(d[j - 1])) --j;
          if (j > from && d[j - 1] == '}') {
            cut = j;
            rest = i + 1;
            break;
          }
        }
        if (cut == std::string::npos) {  // no row end yet: keep reading
          std::memmove(d, d + from, len - from);
          len -= from;
          continue;
        }
        d[cut] = ']';  // a separator byte (white space or the ','), not part of the rest
      }
      char* const begin = d + from - 1;  // the '[' slot: buf[0] or a byte already consumed
      *begin = '[';
      const size_t n = static_cast<size_t>(d + cut + (eof ? 0 : 1) - begin);
      for_each_row(
          parser,
          simdjson::padded_string_view(begin, n, cap - static_cast<size_t>(begin - buf.get())),
          path, on_field, on_row_end);
      std::memmove(d, d + rest, len - rest);
      len -= rest;
    }
  } catch (const Error&) {
    return false;
  }
  return started;
}

}  // namespace dtcl::data::nusc
