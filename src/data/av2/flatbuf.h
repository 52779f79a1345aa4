// A minimal, bounds-checked flatbuffer reader and a small flatbuffer writer,
// enough for the Arrow IPC metadata (Footer, Schema, Message, RecordBatch).
// No flatbuffers library: every offset read is checked against the buffer,
// so a malformed file raises dtcl::Error(kData) instead of reading out of
// bounds.
//
//   FbBuffer buf(bytes, size, path);
//   FbTable footer = buf.root();
//   int16_t version = footer.scalar<int16_t>(0, 0);
//   FbVector blocks = footer.vector(3, 24);   // 24-byte structs
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"

namespace dtcl::data::feather {

class FbTable;

/// A flatbuffer in memory (not owned); `where` names the file in errors.
class FbBuffer {
 public:
  FbBuffer(const uint8_t* data, size_t size, std::string where)
      : data_(data), size_(size), where_(std::move(where)) {}

  /// The root table (uoffset at byte 0).
  FbTable root() const;
  /// The table starting at absolute position `pos`.
  FbTable table_at(size_t pos) const;

  /// Reads a little-endian scalar at `pos`, throwing if it does not fit.
  template <class T>
  T read(size_t pos) const {
    check(pos, sizeof(T));
    T v;
    std::memcpy(&v, data_ + pos, sizeof(T));
    return v;
  }
  /// Throws unless [pos, pos + n) lies inside the buffer.
  void check(size_t pos, size_t n) const {
    DTCL_CHECK(pos <= size_ && n <= size_ - pos, ErrorKind::kData, where_,
               "corrupt Arrow metadata: offset ", pos, " + ", n, " is outside the ", size_,
               "-byte flatbuffer");
  }
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }
  const std::string& where() const { return where_; }

 private:
  const uint8_t* data_;
  size_t size_;
  std::string where_;
};

/// A vector field: `count` elements of `elem_size` bytes from `pos`.
struct FbVector {
  const FbBuffer* buf = nullptr;
  size_t pos = 0;
  size_t count = 0;
  size_t elem_size = 0;
  size_t elem(size_t i) const { return pos + i * elem_size; }
  /// The table an offset element i points to (vectors of tables).
  FbTable table(size_t i) const;
};

/// A table: field lookups through its vtable; absent fields give defaults.
class FbTable {
 public:
  FbTable(const FbBuffer* buf, size_t pos, size_t vtable, size_t vtable_size)
      : buf_(buf), pos_(pos), vt_(vtable), vt_size_(vtable_size) {}

  /// True when field `id` is present.
  bool has(int id) const { return field_offset(id) != 0; }
  template <class T>
  T scalar(int id, T default_value) const {
    size_t off = field_offset(id);
    return off == 0 ? default_value : buf_->read<T>(pos_ + off);
  }
  /// A sub-table (offset field); throws naming `what` when absent.
  FbTable table(int id, const char* what) const;
  /// A vector of `elem_size`-byte elements (4 for offsets); empty when absent.
  FbVector vector(int id, size_t elem_size) const;
  /// A string field; "" when absent.
  std::string string(int id) const;

 private:
  size_t field_offset(int id) const;
  size_t deref(size_t field_pos) const;

  const FbBuffer* buf_;
  size_t pos_, vt_, vt_size_;
};

/// Builds a flatbuffer front to back: a tree of nodes is emitted parent
/// first, so every uoffset points forward as the format requires.
class FbNode {
 public:
  virtual ~FbNode() = default;
  /// Appends the node (and its children) to `out`; returns its position.
  virtual size_t emit(std::vector<uint8_t>& out) const = 0;
};
using FbNodePtr = std::shared_ptr<const FbNode>;

class FbTableBuilder : public FbNode {
 public:
  template <class T>
  FbTableBuilder& scalar(int id, T value) {
    Field f{id, sizeof(T), 0, nullptr};
    std::memcpy(&f.bits, &value, sizeof(T));
    fields_.push_back(f);
    return *this;
  }
  FbTableBuilder& ref(int id, FbNodePtr child) {
    fields_.push_back(Field{id, 4, 0, std::move(child)});
    return *this;
  }
  size_t emit(std::vector<uint8_t>& out) const override;

 private:
  struct Field {
    int id;
    size_t size;
    uint64_t bits;
    FbNodePtr child;
  };
  std::vector<Field> fields_;
};

/// A string node.
FbNodePtr fb_string(const std::string& s);
/// A vector of tables / strings.
FbNodePtr fb_vector(std::vector<FbNodePtr> items);
/// A vector of structs, given as raw little-endian bytes (8-byte aligned).
FbNodePtr fb_struct_vector(std::vector<uint8_t> bytes, size_t count);
inline FbNodePtr fb_table(FbTableBuilder t) {
  return std::make_shared<FbTableBuilder>(std::move(t));
}
/// A finished flatbuffer: root uoffset + `root`, padded to 8 bytes.
std::vector<uint8_t> fb_finish(const FbNode& root);

}  // namespace dtcl::data::feather
