// Feather v2 (Arrow IPC file format) tables, read natively: no Arrow library.
//
// Supports flat schemas of int8..int64, uint8..uint64, float16/32/64, utf8,
// bool and timestamp columns, validity bitmaps, any number of record
// batches, and per-buffer LZ4_FRAME or ZSTD body compression (or none).
// Every length and offset is checked against the file, so a malformed file
// raises dtcl::Error(kData) naming the file — never a crash.
//
//   FeatherTable t = read_feather(".../city_SE3_egovehicle.feather");
//   std::vector<int64_t> ts = t.column<int64_t>("timestamp_ns");
//   std::vector<double> tx = t.column<double>("tx_m");
//   std::vector<float> x = t.column<float>("x");   // float16 widened
//
// column<T> accepts a column whose type converts to T without loss
// (float16 → float, uint16 → int32 / double, ...); any other request throws
// "column 'x' is float16, cannot be read as int32".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dtcl::data::feather {

enum class ColumnType {
  kInt8,
  kInt16,
  kInt32,
  kInt64,
  kUInt8,
  kUInt16,
  kUInt32,
  kUInt64,
  kFloat16,
  kFloat32,
  kFloat64,
  kUtf8,
  kBool,
  kTimestamp,
};

/// "int8", ..., "float16", "utf8", "bool", "timestamp".
const char* column_type_name(ColumnType t);
/// Bytes per value of a fixed-width type (bool: 1 after unpacking; utf8: 0).
int column_type_width(ColumnType t);

/// One decoded column, all record batches concatenated.
struct Column {
  std::string name;
  ColumnType type = ColumnType::kInt8;
  bool nullable = true;
  int64_t null_count = 0;
  /// Fixed-width values (little-endian, `width` bytes each); bool unpacked
  /// to one byte (0/1) per row; utf8: the concatenated string bytes.
  std::vector<uint8_t> values;
  /// utf8 only: num_rows + 1 offsets into `values`.
  std::vector<int64_t> offsets;
  /// One byte per row (1 = valid); empty when the column has no nulls.
  std::vector<uint8_t> validity;

  bool is_valid(int64_t row) const {
    return validity.empty() || validity[static_cast<size_t>(row)] != 0;
  }
};

/// Compression of the record-batch bodies.
enum class Compression { kNone, kLz4Frame, kZstd };

class FeatherTable {
 public:
  FeatherTable() = default;
  FeatherTable(std::string where, int64_t num_rows, std::vector<Column> columns, int num_batches,
               Compression compression)
      : where_(std::move(where)),
        num_rows_(num_rows),
        columns_(std::move(columns)),
        num_batches_(num_batches),
        compression_(compression) {}

  int64_t num_rows() const { return num_rows_; }
  int num_batches() const { return num_batches_; }
  Compression compression() const { return compression_; }
  const std::vector<Column>& columns() const { return columns_; }
  bool has_column(const std::string& name) const;
  /// The column named `name`; throws "no column 'name' (columns: a, b)".
  const Column& get(const std::string& name) const;

  /// Values converted to T (see the banner for the rules). Null entries read
  /// as 0 / "" / false; check Column::is_valid for them.
  /// T: int8_t..int64_t, uint8_t..uint64_t, float, double, bool, std::string.
  template <class T>
  std::vector<T> column(const std::string& name) const;

  /// The value at `row` of any column as text (for `dtcl inspect`); nulls
  /// print as "null".
  std::string format_value(const Column& c, int64_t row) const;

 private:
  std::string where_;
  int64_t num_rows_ = 0;
  std::vector<Column> columns_;
  int num_batches_ = 0;
  Compression compression_ = Compression::kNone;
};

/// Reads and decodes a whole Feather v2 file. Throws dtcl::Error(kIo) when
/// it cannot be read and dtcl::Error(kData) when it is malformed.
FeatherTable read_feather(const std::string& path);
/// Decodes a Feather v2 file held in memory; `where` names it in errors.
FeatherTable parse_feather(const uint8_t* data, size_t size, const std::string& where);

/// IEEE 754 binary16 → float.
float half_to_float(uint16_t h);
/// float → IEEE 754 binary16, rounding to nearest even.
uint16_t float_to_half(float f);

}  // namespace dtcl::data::feather
