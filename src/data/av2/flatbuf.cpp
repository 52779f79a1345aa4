#include "data/av2/flatbuf.h"

#include <algorithm>

namespace dtcl::data::feather {

FbTable FbBuffer::root() const { return table_at(read<uint32_t>(0)); }

FbTable FbBuffer::table_at(size_t pos) const {
  // A table starts with an soffset to its vtable: vtable = pos - soffset.
  int32_t soff = read<int32_t>(pos);
  int64_t vt = static_cast<int64_t>(pos) - soff;
  DTCL_CHECK(vt >= 0 && static_cast<uint64_t>(vt) + 4 <= size_, ErrorKind::kData, where_,
             "corrupt Arrow metadata: vtable at ", vt, " is outside the ", size_,
             "-byte flatbuffer");
  size_t vt_size = read<uint16_t>(static_cast<size_t>(vt));
  size_t tbl_size = read<uint16_t>(static_cast<size_t>(vt) + 2);
  DTCL_CHECK(vt_size >= 4 && vt_size % 2 == 0, ErrorKind::kData, where_,
             "corrupt Arrow metadata: vtable size ", vt_size);
  check(static_cast<size_t>(vt), vt_size);
  check(pos, std::max<size_t>(tbl_size, 4));
  return FbTable(this, pos, static_cast<size_t>(vt), vt_size);
}

FbTable FbVector::table(size_t i) const {
  size_t p = elem(i);
  return buf->table_at(p + buf->read<uint32_t>(p));
}

size_t FbTable::field_offset(int id) const {
  size_t slot = 4 + 2 * static_cast<size_t>(id);
  if (id < 0 || slot + 2 > vt_size_) return 0;
  return buf_->read<uint16_t>(vt_ + slot);
}

size_t FbTable::deref(size_t field_pos) const {
  uint64_t target = static_cast<uint64_t>(field_pos) + buf_->read<uint32_t>(field_pos);
  DTCL_CHECK(target < buf_->size(), ErrorKind::kData, buf_->where(),
             "corrupt Arrow metadata: offset to ", target, " is outside the ", buf_->size(),
             "-byte flatbuffer");
  return static_cast<size_t>(target);
}

FbTable FbTable::table(int id, const char* what) const {
  size_t off = field_offset(id);
  DTCL_CHECK(off != 0, ErrorKind::kData, buf_->where(), "corrupt Arrow metadata: missing ", what);
  return buf_->table_at(deref(pos_ + off));
}

FbVector FbTable::vector(int id, size_t elem_size) const {
  FbVector v;
  v.buf = buf_;
  v.elem_size = elem_size;
  size_t off = field_offset(id);
  if (off == 0) return v;
  size_t p = deref(pos_ + off);
  v.count = buf_->read<uint32_t>(p);
  v.pos = p + 4;
  // count * elem_size cannot overflow: count < 2^32, elem_size <= 24.
  buf_->check(v.pos, v.count * elem_size);
  return v;
}

std::string FbTable::string(int id) const {
  size_t off = field_offset(id);
  if (off == 0) return {};
  size_t p = deref(pos_ + off);
  size_t n = buf_->read<uint32_t>(p);
  buf_->check(p + 4, n);
  return std::string(reinterpret_cast<const char*>(buf_->data() + p + 4), n);
}

namespace {

void pad_to(std::vector<uint8_t>& out, size_t align, size_t extra = 0) {
  while ((out.size() + extra) % align != 0) out.push_back(0);
}

template <class T>
void put(std::vector<uint8_t>& out, size_t pos, T v) {
  std::memcpy(out.data() + pos, &v, sizeof(T));
}

template <class T>
void append(std::vector<uint8_t>& out, T v) {
  size_t p = out.size();
  out.resize(p + sizeof(T));
  put(out, p, v);
}

class FbStringNode : public FbNode {
 public:
  explicit FbStringNode(std::string s) : s_(std::move(s)) {}
  size_t emit(std::vector<uint8_t>& out) const override {
    pad_to(out, 4);
    size_t pos = out.size();
    append<uint32_t>(out, static_cast<uint32_t>(s_.size()));
    out.insert(out.end(), s_.begin(), s_.end());
    out.push_back(0);
    return pos;
  }

 private:
  std::string s_;
};

class FbVectorNode : public FbNode {
 public:
  explicit FbVectorNode(std::vector<FbNodePtr> items) : items_(std::move(items)) {}
  size_t emit(std::vector<uint8_t>& out) const override {
    pad_to(out, 4);
    size_t pos = out.size();
    append<uint32_t>(out, static_cast<uint32_t>(items_.size()));
    size_t slots = out.size();
    out.resize(slots + 4 * items_.size());
    for (size_t i = 0; i < items_.size(); ++i) {
      size_t child = items_[i]->emit(out);
      size_t slot = slots + 4 * i;
      put<uint32_t>(out, slot, static_cast<uint32_t>(child - slot));
    }
    return pos;
  }

 private:
  std::vector<FbNodePtr> items_;
};

class FbStructVectorNode : public FbNode {
 public:
  FbStructVectorNode(std::vector<uint8_t> bytes, size_t count)
      : bytes_(std::move(bytes)), count_(count) {}
  size_t emit(std::vector<uint8_t>& out) const override {
    pad_to(out, 8, 4);  // the elements (after the length) are 8-aligned
    size_t pos = out.size();
    append<uint32_t>(out, static_cast<uint32_t>(count_));
    out.insert(out.end(), bytes_.begin(), bytes_.end());
    return pos;
  }

 private:
  std::vector<uint8_t> bytes_;
  size_t count_;
};

}  // namespace

size_t FbTableBuilder::emit(std::vector<uint8_t>& out) const {
  // Inline layout: soffset, then fields by decreasing size so each is
  // naturally aligned once the table start is 8-aligned.
  std::vector<const Field*> order;
  int max_id = -1;
  for (const Field& f : fields_) {
    order.push_back(&f);
    max_id = std::max(max_id, f.id);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const Field* a, const Field* b) { return a->size > b->size; });
  std::vector<uint16_t> slot(static_cast<size_t>(max_id + 1), 0);
  size_t inline_size = 4;
  std::vector<size_t> at(order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    size_t s = order[i]->size;
    if (s == 8 && inline_size % 8 != 0) inline_size += 8 - inline_size % 8;
    if (s == 4 && inline_size % 4 != 0) inline_size += 4 - inline_size % 4;
    if (s == 2 && inline_size % 2 != 0) inline_size += 1;
    at[i] = inline_size;
    slot[static_cast<size_t>(order[i]->id)] = static_cast<uint16_t>(inline_size);
    inline_size += s;
  }
  size_t vt_size = 4 + 2 * slot.size();
  pad_to(out, 2);
  pad_to(out, 8, vt_size);
  size_t vt = out.size();
  append<uint16_t>(out, static_cast<uint16_t>(vt_size));
  append<uint16_t>(out, static_cast<uint16_t>(inline_size));
  for (uint16_t s : slot) append<uint16_t>(out, s);
  size_t pos = out.size();
  out.resize(pos + inline_size, 0);
  put<int32_t>(out, pos, static_cast<int32_t>(pos - vt));
  for (size_t i = 0; i < order.size(); ++i) {
    if (!order[i]->child) std::memcpy(out.data() + pos + at[i], &order[i]->bits, order[i]->size);
  }
  for (size_t i = 0; i < order.size(); ++i) {
    if (!order[i]->child) continue;
    size_t child = order[i]->child->emit(out);
    size_t field = pos + at[i];
    put<uint32_t>(out, field, static_cast<uint32_t>(child - field));
  }
  return pos;
}

FbNodePtr fb_string(const std::string& s) { return std::make_shared<FbStringNode>(s); }
FbNodePtr fb_vector(std::vector<FbNodePtr> items) {
  return std::make_shared<FbVectorNode>(std::move(items));
}
FbNodePtr fb_struct_vector(std::vector<uint8_t> bytes, size_t count) {
  return std::make_shared<FbStructVectorNode>(std::move(bytes), count);
}

std::vector<uint8_t> fb_finish(const FbNode& root) {
  std::vector<uint8_t> out(4, 0);
  size_t pos = root.emit(out);
  put<uint32_t>(out, 0, static_cast<uint32_t>(pos));
  pad_to(out, 8);
  return out;
}

}  // namespace dtcl::data::feather
