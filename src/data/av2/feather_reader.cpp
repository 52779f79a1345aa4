// Feather v2 / Arrow IPC file reader (see feather_table.h). Layout facts:
// shared/spec/data.md §5. Metadata flatbuffers are walked by flatbuf.h;
// bodies are sliced per buffer and decompressed with liblz4's frame API
// (linked blocks occur, so a per-block decoder would be wrong) or libzstd.
#include <lz4frame.h>
#include <zstd.h>

#include <fstream>
#include <memory>

#include "data/av2/feather_table.h"
#include "data/av2/flatbuf.h"

namespace dtcl::data::feather {

namespace {

constexpr char kMagic[6] = {'A', 'R', 'R', 'O', 'W', '1'};
// Rows per record batch are bounded so that rows * 8 can never overflow.
constexpr int64_t kMaxRows = int64_t{1} << 40;
// Largest accepted expansion of one compressed buffer. LZ4 cannot exceed
// ~255:1; ZSTD can, so a generous cap still rejects absurd length prefixes
// before anything is allocated.
constexpr int64_t kMaxLz4Ratio = 256;
constexpr int64_t kMaxZstdRatio = 16384;

// A buffer of one column in one batch: either a view into the file or
// decompressed storage.
struct Bytes {
  const uint8_t* p = nullptr;
  size_t n = 0;
  std::vector<uint8_t> storage;
};

struct BodyReader {
  const uint8_t* body;
  int64_t body_len;
  Compression compression;
  const std::string& where;

  void lz4(const uint8_t* src, size_t n, uint8_t* dst, size_t cap) const {
    LZ4F_dctx* ctx = nullptr;
    DTCL_CHECK(!LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)),
               ErrorKind::kRuntime, where, "cannot create an LZ4 decompression context");
    std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(
        ctx, LZ4F_freeDecompressionContext);
    size_t in = 0, out = 0;
    bool done = false;
    while (in < n) {
      size_t dst_size = cap - out, src_size = n - in;
      size_t r = LZ4F_decompress(ctx, dst + out, &dst_size, src + in, &src_size, nullptr);
      DTCL_CHECK(!LZ4F_isError(r), ErrorKind::kData, where,
                 "corrupt LZ4 frame in a record batch: ", LZ4F_getErrorName(r));
      in += src_size;
      out += dst_size;
      if (r == 0) {
        done = true;
        break;
      }
      DTCL_CHECK(dst_size != 0 || src_size != 0, ErrorKind::kData, where,
                 "LZ4 frame decodes to more than the declared ", cap, " bytes");
    }
    DTCL_CHECK(done, ErrorKind::kData, where, "truncated LZ4 frame in a record batch");
    DTCL_CHECK(out == cap, ErrorKind::kData, where, "LZ4 frame decodes to ", out,
               " bytes, the buffer declares ", cap);
  }

  // Buffer (offset, length) of the body; `max_expected` bounds the declared
  // uncompressed size (the size the schema implies plus padding).
  Bytes get(int64_t offset, int64_t length, int64_t max_expected) const {
    DTCL_CHECK(offset >= 0 && length >= 0 && offset <= body_len && length <= body_len - offset,
               ErrorKind::kData, where, "buffer [", offset, ", +", length,
               ") is outside the record batch body of ", body_len, " bytes");
    Bytes b;
    const uint8_t* src = body + offset;
    if (length == 0) return b;
    if (compression == Compression::kNone) {
      b.p = src;
      b.n = static_cast<size_t>(length);
      return b;
    }
    DTCL_CHECK(length >= 8, ErrorKind::kData, where, "compressed buffer of ", length,
               " bytes has no length prefix");
    int64_t raw_len;
    std::memcpy(&raw_len, src, 8);
    const uint8_t* payload = src + 8;
    size_t payload_n = static_cast<size_t>(length - 8);
    if (raw_len == -1) {  // stored uncompressed
      b.p = payload;
      b.n = payload_n;
      return b;
    }
    int64_t ratio = compression == Compression::kZstd ? kMaxZstdRatio : kMaxLz4Ratio;
    DTCL_CHECK(raw_len >= 0 && raw_len <= max_expected &&
                   raw_len <= ratio * static_cast<int64_t>(payload_n) + 64,
               ErrorKind::kData, where, "compressed buffer declares ", raw_len,
               " bytes, expected at most ", max_expected);
    b.storage.resize(static_cast<size_t>(raw_len));
    if (compression == Compression::kLz4Frame) {
      lz4(payload, payload_n, b.storage.data(), b.storage.size());
    } else {
      size_t r = ZSTD_decompress(b.storage.data(), b.storage.size(), payload, payload_n);
      DTCL_CHECK(!ZSTD_isError(r), ErrorKind::kData, where,
                 "corrupt ZSTD frame in a record batch: ", ZSTD_getErrorName(r));
      DTCL_CHECK(r == b.storage.size(), ErrorKind::kData, where, "ZSTD frame decodes to ", r,
                 " bytes, the buffer declares ", b.storage.size());
    }
    b.p = b.storage.data();
    b.n = b.storage.size();
    return b;
  }
};

ColumnType parse_type(const FbTable& field, const std::string& name, const std::string& where) {
  uint8_t tag = field.scalar<uint8_t>(2, 0);
  switch (tag) {
    case 2: {  // Int
      FbTable t = field.table(3, "Int type");
      int32_t bits = t.scalar<int32_t>(0, 0);
      bool is_signed = t.scalar<uint8_t>(1, 0) != 0;
      switch (bits) {
        case 8: return is_signed ? ColumnType::kInt8 : ColumnType::kUInt8;
        case 16: return is_signed ? ColumnType::kInt16 : ColumnType::kUInt16;
        case 32: return is_signed ? ColumnType::kInt32 : ColumnType::kUInt32;
        case 64: return is_signed ? ColumnType::kInt64 : ColumnType::kUInt64;
        default:
          DTCL_FAIL(ErrorKind::kData, where, "column '", name, "': integer bit width ", bits,
                    " is not 8, 16, 32 or 64");
      }
    }
    case 3: {  // FloatingPoint
      int16_t precision = field.table(3, "FloatingPoint type").scalar<int16_t>(0, 0);
      if (precision == 0) return ColumnType::kFloat16;
      if (precision == 1) return ColumnType::kFloat32;
      if (precision == 2) return ColumnType::kFloat64;
      DTCL_FAIL(ErrorKind::kData, where, "column '", name, "': unknown float precision ",
                precision);
    }
    case 5: return ColumnType::kUtf8;
    case 6: return ColumnType::kBool;
    case 10: return ColumnType::kTimestamp;
    default: break;
  }
  static const char* kNames[] = {"NONE",          "Null",     "Int",       "FloatingPoint",
                                 "Binary",        "Utf8",     "Bool",      "Decimal",
                                 "Date",          "Time",     "Timestamp", "Interval",
                                 "List",          "Struct",   "Union",     "FixedSizeBinary",
                                 "FixedSizeList", "Map",      "Duration",  "LargeBinary",
                                 "LargeUtf8",     "LargeList"};
  std::string type_name = tag < sizeof(kNames) / sizeof(kNames[0])
                              ? kNames[tag]
                              : "#" + std::to_string(static_cast<int>(tag));
  DTCL_FAIL(ErrorKind::kData, where, "column '", name, "': unsupported Arrow type ", type_name,
            " (supported: int, uint, float16/32/64, utf8, bool, timestamp)");
}

std::vector<Column> parse_schema(const FbTable& schema, const std::string& where) {
  DTCL_CHECK(schema.scalar<int16_t>(0, 0) == 0, ErrorKind::kData, where,
             "big-endian Arrow files are not supported");
  FbVector fields = schema.vector(1, 4);
  std::vector<Column> cols;
  for (size_t i = 0; i < fields.count; ++i) {
    FbTable f = fields.table(i);
    Column c;
    c.name = f.string(0);
    c.nullable = f.scalar<uint8_t>(1, 0) != 0;
    DTCL_CHECK(!f.has(4), ErrorKind::kData, where, "column '", c.name,
               "': dictionary-encoded columns are not supported");
    c.type = parse_type(f, c.name, where);
    DTCL_CHECK(f.vector(5, 4).count == 0, ErrorKind::kData, where, "column '", c.name,
               "': nested types are not supported");
    cols.push_back(std::move(c));
  }
  return cols;
}

void unpack_bits(const uint8_t* bits, int64_t n, std::vector<uint8_t>& out) {
  size_t base = out.size();
  out.resize(base + static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i)
    out[base + static_cast<size_t>(i)] = (bits[i >> 3] >> (i & 7)) & 1;
}

// Appends one batch's buffers of column `c` (`length` rows).
void append_batch(Column& c, const BodyReader& body, const FbVector& buffers, size_t& next_buf,
                  int64_t length, int64_t null_count, int64_t rows_before,
                  const std::string& where) {
  auto buffer = [&](int64_t expected_max) {
    size_t p = buffers.elem(next_buf++);
    return body.get(buffers.buf->read<int64_t>(p), buffers.buf->read<int64_t>(p + 8), expected_max);
  };
  int64_t bitmap_bytes = (length + 7) / 8;
  Bytes validity = buffer(bitmap_bytes + 64);
  if (null_count > 0) {
    DTCL_CHECK(static_cast<int64_t>(validity.n) >= bitmap_bytes, ErrorKind::kData, where,
               "column '", c.name, "': validity bitmap has ", validity.n, " bytes, ", length,
               " rows need ", bitmap_bytes);
    if (c.validity.empty()) c.validity.assign(static_cast<size_t>(rows_before), 1);
    unpack_bits(validity.p, length, c.validity);
  } else if (!c.validity.empty()) {
    c.validity.resize(c.validity.size() + static_cast<size_t>(length), 1);
  }
  c.null_count += null_count;

  if (c.type == ColumnType::kUtf8) {
    int64_t need = (length + 1) * 4;
    Bytes offs = buffer(need + 64);
    DTCL_CHECK(static_cast<int64_t>(offs.n) >= need, ErrorKind::kData, where, "column '", c.name,
               "': offsets buffer has ", offs.n, " bytes, ", length, " rows need ", need);
    std::vector<int32_t> o(static_cast<size_t>(length + 1));
    std::memcpy(o.data(), offs.p, static_cast<size_t>(need));
    DTCL_CHECK(o[0] >= 0, ErrorKind::kData, where, "column '", c.name, "': negative string offset");
    for (int64_t i = 0; i < length; ++i) {
      DTCL_CHECK(o[i + 1] >= o[i], ErrorKind::kData, where, "column '", c.name,
                 "': string offsets decrease at row ", rows_before + i);
    }
    Bytes data = buffer(int64_t{o.back()} + 64);
    DTCL_CHECK(static_cast<int64_t>(data.n) >= o.back(), ErrorKind::kData, where, "column '",
               c.name, "': string data has ", data.n, " bytes, offsets reach ", o.back());
    if (c.offsets.empty()) c.offsets.push_back(0);
    int64_t base = static_cast<int64_t>(c.values.size());
    c.values.insert(c.values.end(), data.p + o[0], data.p + o.back());
    for (int64_t i = 1; i <= length; ++i) c.offsets.push_back(base + o[i] - o[0]);
    return;
  }
  if (c.type == ColumnType::kBool) {
    Bytes bits = buffer(bitmap_bytes + 64);
    DTCL_CHECK(static_cast<int64_t>(bits.n) >= bitmap_bytes, ErrorKind::kData, where, "column '",
               c.name, "': bool buffer has ", bits.n, " bytes, ", length, " rows need ",
               bitmap_bytes);
    unpack_bits(bits.p, length, c.values);
    return;
  }
  int64_t need = length * column_type_width(c.type);
  Bytes vals = buffer(need + 64);
  DTCL_CHECK(static_cast<int64_t>(vals.n) >= need, ErrorKind::kData, where, "column '", c.name,
             "': values buffer has ", vals.n, " bytes, ", length, " rows need ", need);
  c.values.insert(c.values.end(), vals.p, vals.p + need);
}

}  // namespace

// Kept as one function (81 lines): the checks of the file's framing
// (magics, footer length, schema, batch offsets) are one sequence, each
// bounding the reads of the next.
FeatherTable parse_feather(const uint8_t* data, size_t size, const std::string& where) {
  DTCL_CHECK(size >= 8 + 10 && std::memcmp(data, kMagic, 6) == 0 &&
                 std::memcmp(data + size - 6, kMagic, 6) == 0,
             ErrorKind::kData, where,
             "not a Feather v2 / Arrow IPC file (missing ARROW1 magic at start or end)");
  int32_t footer_len;
  std::memcpy(&footer_len, data + size - 10, 4);
  DTCL_CHECK(footer_len > 0 && static_cast<size_t>(footer_len) <= size - 18, ErrorKind::kData,
             where, "footer length ", footer_len, " does not fit a ", size, "-byte file");
  size_t footer_pos = size - 10 - static_cast<size_t>(footer_len);
  FbBuffer footer_buf(data + footer_pos, static_cast<size_t>(footer_len), where);
  FbTable footer = footer_buf.root();
  std::vector<Column> cols = parse_schema(footer.table(1, "schema"), where);
  DTCL_CHECK(footer.vector(2, 24).count == 0, ErrorKind::kData, where,
             "dictionary batches are not supported");
  FbVector blocks = footer.vector(3, 24);

  int64_t num_rows = 0;
  Compression file_compression = Compression::kNone;
  for (size_t b = 0; b < blocks.count; ++b) {
    size_t bp = blocks.elem(b);
    int64_t offset = footer_buf.read<int64_t>(bp);
    int32_t meta_len = footer_buf.read<int32_t>(bp + 8);
    int64_t body_len = footer_buf.read<int64_t>(bp + 16);
    int64_t limit = static_cast<int64_t>(footer_pos);
    DTCL_CHECK(offset >= 8 && meta_len >= 8 && body_len >= 0 && offset <= limit &&
                   meta_len <= limit - offset && body_len <= limit - offset - meta_len,
               ErrorKind::kData, where, "record batch ", b, " [offset ", offset, ", metadata ",
               meta_len, ", body ", body_len, "] lies outside the file");
    const uint8_t* msg = data + offset;
    uint32_t first;
    std::memcpy(&first, msg, 4);
    size_t prefix = first == 0xFFFFFFFFu ? 8 : 4;  // pre-0.15 files lack the marker
    int32_t fb_len;
    std::memcpy(&fb_len, msg + prefix - 4, 4);
    DTCL_CHECK(
        fb_len > 0 && static_cast<int64_t>(fb_len) <= meta_len - static_cast<int64_t>(prefix),
        ErrorKind::kData, where, "record batch ", b, ": message length ", fb_len, " exceeds its ",
        meta_len, "-byte metadata block");
    FbBuffer msg_buf(msg + prefix, static_cast<size_t>(fb_len), where);
    FbTable message = msg_buf.root();
    DTCL_CHECK(message.scalar<uint8_t>(1, 0) == 3, ErrorKind::kData, where, "block ", b,
               " is not a record batch (message type ",
               static_cast<int>(message.scalar<uint8_t>(1, 0)), ")");
    FbTable batch = message.table(2, "record batch header");
    int64_t length = batch.scalar<int64_t>(0, 0);
    DTCL_CHECK(length >= 0 && length <= kMaxRows, ErrorKind::kData, where, "record batch ", b,
               ": invalid row count ", length);
    Compression compression = Compression::kNone;
    if (batch.has(3)) {
      FbTable comp = batch.table(3, "compression");
      int8_t codec = comp.scalar<int8_t>(0, 0);
      DTCL_CHECK(codec == 0 || codec == 1, ErrorKind::kData, where, "unknown compression codec ",
                 static_cast<int>(codec));
      DTCL_CHECK(comp.scalar<int8_t>(1, 0) == 0, ErrorKind::kData, where,
                 "only per-buffer compression is supported");
      compression = codec == 0 ? Compression::kLz4Frame : Compression::kZstd;
      file_compression = compression;
    }
    FbVector nodes = batch.vector(1, 16);
    FbVector buffers = batch.vector(2, 16);
    DTCL_CHECK(nodes.count == cols.size(), ErrorKind::kData, where, "record batch ", b, " has ",
               nodes.count, " field nodes for ", cols.size(), " columns");
    size_t need_buffers = 0;
    for (const Column& c : cols) need_buffers += c.type == ColumnType::kUtf8 ? 3 : 2;
    DTCL_CHECK(buffers.count == need_buffers, ErrorKind::kData, where, "record batch ", b, " has ",
               buffers.count, " buffers, its columns need ", need_buffers);
    BodyReader body{data + offset + meta_len, body_len, compression, where};
    size_t next_buf = 0;
    for (size_t i = 0; i < cols.size(); ++i) {
      int64_t node_len = msg_buf.read<int64_t>(nodes.elem(i));
      int64_t nulls = msg_buf.read<int64_t>(nodes.elem(i) + 8);
      DTCL_CHECK(node_len == length && nulls >= 0 && nulls <= length, ErrorKind::kData, where,
                 "record batch ", b, ", column '", cols[i].name, "': ", node_len, " rows and ",
                 nulls, " nulls in a batch of ", length, " rows");
      append_batch(cols[i], body, buffers, next_buf, length, nulls, num_rows, where);
    }
    num_rows += length;
  }
  return FeatherTable(where, num_rows, std::move(cols), static_cast<int>(blocks.count),
                      file_compression);
}

FeatherTable read_feather(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  DTCL_CHECK(in.good(), ErrorKind::kIo, path, "cannot open the Feather file");
  std::streamoff n = in.tellg();
  DTCL_CHECK(n >= 0, ErrorKind::kIo, path, "cannot read the Feather file");
  std::vector<uint8_t> bytes(static_cast<size_t>(n));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), n);
  DTCL_CHECK(in.good() || n == 0, ErrorKind::kIo, path, "cannot read the Feather file");
  return parse_feather(bytes.data(), bytes.size(), path);
}

}  // namespace dtcl::data::feather
