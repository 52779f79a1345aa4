// Writes Feather v2 (Arrow IPC file format) tables, uncompressed or with
// per-buffer LZ4_FRAME compression — the files pyarrow's
// `feather.write_feather` makes. Used by the synthetic world's Argoverse 2
// output and by the tests.
//
//   FeatherWriter w;
//   w.add("timestamp_ns", std::vector<int64_t>{...});
//   w.add("tx_m", std::vector<double>{...});
//   w.add_float16("x", xs);                       // lidar xyz
//   w.add_strings("sensor_name", names);
//   w.write("city_SE3_egovehicle.feather", Compression::kLz4Frame);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "data/av2/feather_table.h"

namespace dtcl::synth {

using data::feather::Column;
using data::feather::Compression;

class FeatherWriter {
 public:
  /// A numeric column; T: int8_t..int64_t, uint8_t..uint64_t, float, double.
  template <class T>
  FeatherWriter& add(const std::string& name, const std::vector<T>& values);
  /// A float16 column (values rounded to nearest even).
  FeatherWriter& add_float16(const std::string& name, const std::vector<float>& values);
  FeatherWriter& add_strings(const std::string& name, const std::vector<std::string>& values);
  FeatherWriter& add_bools(const std::string& name, const std::vector<bool>& values);
  /// Any column in the reader's representation (Column::validity may mark
  /// nulls; null_count is recomputed).
  FeatherWriter& add_column(Column column);

  /// The file's bytes; record batches hold at most `max_rows_per_batch` rows.
  /// Throws dtcl::Error(kData) if the columns have different lengths.
  std::vector<uint8_t> encode(Compression compression = Compression::kLz4Frame,
                              int64_t max_rows_per_batch = 65536) const;
  /// encode() written atomically to `path`.
  void write(const std::string& path, Compression compression = Compression::kLz4Frame,
             int64_t max_rows_per_batch = 65536) const;

 private:
  std::vector<Column> columns_;
};

}  // namespace dtcl::synth
