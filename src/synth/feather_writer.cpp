// Feather v2 writer. Layout (shared/spec/data.md §5.2): magic, schema
// message, one message + body per record batch, end-of-stream marker,
// footer flatbuffer, footer length, magic. Bodies hold each buffer 8-byte
// aligned; with LZ4 each non-empty buffer is an int64 uncompressed length
// followed by one LZ4 frame.
#include "synth/feather_writer.h"

#include <lz4frame.h>

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "data/av2/flatbuf.h"

namespace dtcl::synth {

using namespace data::feather;

namespace {

template <class T>
ColumnType type_of() {
  if constexpr (std::is_same_v<T, int8_t>)
    return ColumnType::kInt8;
  else if constexpr (std::is_same_v<T, int16_t>)
    return ColumnType::kInt16;
  else if constexpr (std::is_same_v<T, int32_t>)
    return ColumnType::kInt32;
  else if constexpr (std::is_same_v<T, int64_t>)
    return ColumnType::kInt64;
  else if constexpr (std::is_same_v<T, uint8_t>)
    return ColumnType::kUInt8;
  else if constexpr (std::is_same_v<T, uint16_t>)
    return ColumnType::kUInt16;
  else if constexpr (std::is_same_v<T, uint32_t>)
    return ColumnType::kUInt32;
  else if constexpr (std::is_same_v<T, uint64_t>)
    return ColumnType::kUInt64;
  else if constexpr (std::is_same_v<T, float>)
    return ColumnType::kFloat32;
  else
    return ColumnType::kFloat64;
}

int64_t rows_of(const Column& c) {
  if (c.type == ColumnType::kUtf8)
    return c.offsets.empty() ? 0 : static_cast<int64_t>(c.offsets.size()) - 1;
  return static_cast<int64_t>(c.values.size()) / column_type_width(c.type);
}

// Arrow `Type` union member (tag, table) of a column.
std::pair<uint8_t, FbNodePtr> arrow_type(ColumnType t) {
  FbTableBuilder tb;
  switch (t) {
    case ColumnType::kInt8:
    case ColumnType::kInt16:
    case ColumnType::kInt32:
    case ColumnType::kInt64:
    case ColumnType::kUInt8:
    case ColumnType::kUInt16:
    case ColumnType::kUInt32:
    case ColumnType::kUInt64: {
      bool is_signed = t == ColumnType::kInt8 || t == ColumnType::kInt16 ||
                       t == ColumnType::kInt32 || t == ColumnType::kInt64;
      tb.scalar<int32_t>(0, 8 * column_type_width(t)).scalar<uint8_t>(1, is_signed ? 1 : 0);
      return {2, fb_table(tb)};
    }
    case ColumnType::kFloat16: tb.scalar<int16_t>(0, 0); return {3, fb_table(tb)};
    case ColumnType::kFloat32: tb.scalar<int16_t>(0, 1); return {3, fb_table(tb)};
    case ColumnType::kFloat64: tb.scalar<int16_t>(0, 2); return {3, fb_table(tb)};
    case ColumnType::kUtf8: return {5, fb_table(tb)};
    case ColumnType::kBool: return {6, fb_table(tb)};
    case ColumnType::kTimestamp:
      tb.scalar<int16_t>(0, 3);  // TimeUnit NANOSECOND
      return {10, fb_table(tb)};
  }
  return {0, fb_table(tb)};
}

FbNodePtr schema_node(const std::vector<Column>& cols) {
  std::vector<FbNodePtr> fields;
  for (const Column& c : cols) {
    auto [tag, type] = arrow_type(c.type);
    FbTableBuilder f;
    f.ref(0, fb_string(c.name)).scalar<uint8_t>(1, 1).scalar<uint8_t>(2, tag).ref(3, type);
    f.ref(5, fb_vector({}));
    fields.push_back(fb_table(f));
  }
  FbTableBuilder s;
  s.scalar<int16_t>(0, 0).ref(1, fb_vector(std::move(fields)));
  return fb_table(s);
}

template <class T>
void put_le(std::vector<uint8_t>& out, T v) {
  size_t p = out.size();
  out.resize(p + sizeof(T));
  std::memcpy(out.data() + p, &v, sizeof(T));
}

void pad8(std::vector<uint8_t>& out) {
  while (out.size() % 8 != 0) out.push_back(0);
}

// An encapsulated message: continuation, length, flatbuffer padded to 8.
void append_message(std::vector<uint8_t>& out, const std::vector<uint8_t>& fb) {
  put_le<uint32_t>(out, 0xFFFFFFFFu);
  put_le<int32_t>(out, static_cast<int32_t>(fb.size()));
  out.insert(out.end(), fb.begin(), fb.end());
  pad8(out);
}

std::vector<uint8_t> pack_bits(const uint8_t* v, int64_t n) {
  std::vector<uint8_t> bits(static_cast<size_t>((n + 7) / 8), 0);
  for (int64_t i = 0; i < n; ++i) {
    if (v[i]) bits[static_cast<size_t>(i >> 3)] |= static_cast<uint8_t>(1u << (i & 7));
  }
  return bits;
}

struct BodyBuilder {
  Compression compression;
  std::vector<uint8_t> body;
  std::vector<uint8_t> buffers;  // Buffer structs {offset, length}

  void add(const uint8_t* p, size_t n) {
    pad8(body);
    int64_t offset = static_cast<int64_t>(body.size());
    if (n > 0 && compression == Compression::kLz4Frame) {
      put_le<int64_t>(body, static_cast<int64_t>(n));
      LZ4F_preferences_t prefs;
      std::memset(&prefs, 0, sizeof(prefs));
      prefs.frameInfo.blockSizeID = LZ4F_max64KB;
      prefs.frameInfo.blockMode = LZ4F_blockLinked;
      size_t bound = LZ4F_compressFrameBound(n, &prefs);
      size_t at = body.size();
      body.resize(at + bound);
      size_t r = LZ4F_compressFrame(body.data() + at, bound, p, n, &prefs);
      DTCL_CHECK(!LZ4F_isError(r), ErrorKind::kRuntime, "",
                 "LZ4 compression failed: ", LZ4F_getErrorName(r));
      body.resize(at + r);
    } else if (n > 0) {
      body.insert(body.end(), p, p + n);
    }
    put_le<int64_t>(buffers, offset);
    put_le<int64_t>(buffers, static_cast<int64_t>(body.size()) - offset);
  }
};

}  // namespace

template <class T>
FeatherWriter& FeatherWriter::add(const std::string& name, const std::vector<T>& values) {
  Column c;
  c.name = name;
  c.type = type_of<T>();
  c.values.resize(values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(c.values.data(), values.data(), c.values.size());
  return add_column(std::move(c));
}

template FeatherWriter& FeatherWriter::add<int8_t>(const std::string&, const std::vector<int8_t>&);
template FeatherWriter& FeatherWriter::add<int16_t>(const std::string&,
                                                    const std::vector<int16_t>&);
template FeatherWriter& FeatherWriter::add<int32_t>(const std::string&,
                                                    const std::vector<int32_t>&);
template FeatherWriter& FeatherWriter::add<int64_t>(const std::string&,
                                                    const std::vector<int64_t>&);
template FeatherWriter& FeatherWriter::add<uint8_t>(const std::string&,
                                                    const std::vector<uint8_t>&);
template FeatherWriter& FeatherWriter::add<uint16_t>(const std::string&,
                                                     const std::vector<uint16_t>&);
template FeatherWriter& FeatherWriter::add<uint32_t>(const std::string&,
                                                     const std::vector<uint32_t>&);
template FeatherWriter& FeatherWriter::add<uint64_t>(const std::string&,
                                                     const std::vector<uint64_t>&);
template FeatherWriter& FeatherWriter::add<float>(const std::string&, const std::vector<float>&);
template FeatherWriter& FeatherWriter::add<double>(const std::string&, const std::vector<double>&);

FeatherWriter& FeatherWriter::add_float16(const std::string& name,
                                          const std::vector<float>& values) {
  Column c;
  c.name = name;
  c.type = ColumnType::kFloat16;
  c.values.resize(values.size() * 2);
  for (size_t i = 0; i < values.size(); ++i) {
    uint16_t h = float_to_half(values[i]);
    std::memcpy(c.values.data() + 2 * i, &h, 2);
  }
  return add_column(std::move(c));
}

FeatherWriter& FeatherWriter::add_strings(const std::string& name,
                                          const std::vector<std::string>& values) {
  Column c;
  c.name = name;
  c.type = ColumnType::kUtf8;
  c.offsets.push_back(0);
  for (const std::string& s : values) {
    c.values.insert(c.values.end(), s.begin(), s.end());
    c.offsets.push_back(static_cast<int64_t>(c.values.size()));
  }
  return add_column(std::move(c));
}

FeatherWriter& FeatherWriter::add_bools(const std::string& name, const std::vector<bool>& values) {
  Column c;
  c.name = name;
  c.type = ColumnType::kBool;
  for (bool b : values) c.values.push_back(b ? 1 : 0);
  return add_column(std::move(c));
}

FeatherWriter& FeatherWriter::add_column(Column column) {
  if (column.type == ColumnType::kUtf8 && column.offsets.empty()) column.offsets.push_back(0);
  column.null_count =
      static_cast<int64_t>(std::count(column.validity.begin(), column.validity.end(), uint8_t{0}));
  columns_.push_back(std::move(column));
  return *this;
}

// Kept as one function (93 lines): it writes the Arrow IPC file front to
// back (magic, schema message, record batches, footer, magic), and the
// offsets the footer records are the positions written just above them.
std::vector<uint8_t> FeatherWriter::encode(Compression compression,
                                           int64_t max_rows_per_batch) const {
  DTCL_CHECK(compression != Compression::kZstd, ErrorKind::kUsage, "feather",
             "the writer supports no compression or LZ4 only");
  DTCL_CHECK(max_rows_per_batch >= 1, ErrorKind::kUsage, "feather",
             "max_rows_per_batch must be >= 1, got ", max_rows_per_batch);
  int64_t rows = columns_.empty() ? 0 : rows_of(columns_[0]);
  for (const Column& c : columns_) {
    DTCL_CHECK(rows_of(c) == rows, ErrorKind::kData, c.name, "column has ", rows_of(c),
               " rows, the first column has ", rows);
    DTCL_CHECK(c.validity.empty() || static_cast<int64_t>(c.validity.size()) == rows,
               ErrorKind::kData, c.name, "validity has ", c.validity.size(), " entries for ", rows,
               " rows");
  }

  std::vector<uint8_t> out = {'A', 'R', 'R', 'O', 'W', '1', 0, 0};
  FbTableBuilder schema_msg;
  schema_msg.scalar<int16_t>(0, 4).scalar<uint8_t>(1, 1).ref(2, schema_node(columns_));
  schema_msg.scalar<int64_t>(3, 0);
  append_message(out, fb_finish(schema_msg));

  std::vector<uint8_t> blocks;
  int64_t num_batches = 0;
  for (int64_t start = 0; start < rows || (rows == 0 && num_batches == 0);
       start += max_rows_per_batch) {
    int64_t n = std::min(max_rows_per_batch, rows - start);
    BodyBuilder body{compression, {}, {}};
    std::vector<uint8_t> nodes;
    for (const Column& c : columns_) {
      int64_t nulls = 0;
      std::vector<uint8_t> validity;
      if (!c.validity.empty()) {
        nulls = std::count(c.validity.begin() + start, c.validity.begin() + start + n, 0);
        if (nulls > 0) validity = pack_bits(c.validity.data() + start, n);
      }
      put_le<int64_t>(nodes, n);
      put_le<int64_t>(nodes, nulls);
      body.add(validity.data(), validity.size());
      if (c.type == ColumnType::kUtf8) {
        std::vector<int32_t> offs(static_cast<size_t>(n + 1));
        int64_t base = c.offsets[static_cast<size_t>(start)];
        for (int64_t i = 0; i <= n; ++i) {
          offs[static_cast<size_t>(i)] =
              static_cast<int32_t>(c.offsets[static_cast<size_t>(start + i)] - base);
        }
        body.add(reinterpret_cast<const uint8_t*>(offs.data()), offs.size() * 4);
        body.add(c.values.data() + base, static_cast<size_t>(offs.back()));
      } else if (c.type == ColumnType::kBool) {
        std::vector<uint8_t> bits = pack_bits(c.values.data() + start, n);
        body.add(bits.data(), bits.size());
      } else {
        size_t w = static_cast<size_t>(column_type_width(c.type));
        body.add(c.values.data() + static_cast<size_t>(start) * w, static_cast<size_t>(n) * w);
      }
    }
    pad8(body.body);
    FbTableBuilder batch;
    batch.scalar<int64_t>(0, n)
        .ref(1, fb_struct_vector(nodes, columns_.size()))
        .ref(2, fb_struct_vector(body.buffers, body.buffers.size() / 16));
    if (compression == Compression::kLz4Frame) {
      FbTableBuilder comp;
      comp.scalar<int8_t>(0, 0).scalar<int8_t>(1, 0);
      batch.ref(3, fb_table(comp));
    }
    FbTableBuilder msg;
    msg.scalar<int16_t>(0, 4).scalar<uint8_t>(1, 3).ref(2, fb_table(batch));
    msg.scalar<int64_t>(3, static_cast<int64_t>(body.body.size()));
    int64_t offset = static_cast<int64_t>(out.size());
    append_message(out, fb_finish(msg));
    int32_t meta_len = static_cast<int32_t>(static_cast<int64_t>(out.size()) - offset);
    out.insert(out.end(), body.body.begin(), body.body.end());
    put_le<int64_t>(blocks, offset);
    put_le<int32_t>(blocks, meta_len);
    put_le<int32_t>(blocks, 0);
    put_le<int64_t>(blocks, static_cast<int64_t>(body.body.size()));
    ++num_batches;
    if (rows == 0) break;
  }
  put_le<uint32_t>(out, 0xFFFFFFFFu);  // end of stream
  put_le<int32_t>(out, 0);

  FbTableBuilder footer;
  footer.scalar<int16_t>(0, 4)
      .ref(1, schema_node(columns_))
      .ref(2, fb_struct_vector({}, 0))
      .ref(3, fb_struct_vector(blocks, static_cast<size_t>(num_batches)));
  std::vector<uint8_t> fb = fb_finish(footer);
  out.insert(out.end(), fb.begin(), fb.end());
  put_le<int32_t>(out, static_cast<int32_t>(fb.size()));
  for (char ch : {'A', 'R', 'R', 'O', 'W', '1'}) out.push_back(static_cast<uint8_t>(ch));
  return out;
}

void FeatherWriter::write(const std::string& path, Compression compression,
                          int64_t max_rows_per_batch) const {
  std::vector<uint8_t> bytes = encode(compression, max_rows_per_batch);
  io::write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace dtcl::synth
