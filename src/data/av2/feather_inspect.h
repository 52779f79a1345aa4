// Human- and machine-readable dumps of a Feather table (`dtcl inspect`).
//
//   FeatherTable t = read_feather(path);
//   print_feather_summary(t, path, 5, std::cout);   // schema, rows, first 5 rows
//   print_feather_json(t, path, std::cout);         // every column as JSON
#pragma once

#include <ostream>
#include <string>

#include "data/av2/feather_table.h"

namespace dtcl::data::feather {

/// Schema (name, type, null count per column), row / batch counts and
/// compression, then the first `rows` rows as an aligned text table.
void print_feather_summary(const FeatherTable& t, const std::string& path, int rows,
                           std::ostream& os);

/// {"file", "num_rows", "num_batches", "compression", "schema": [{"name",
/// "type", "null_count"}], "columns": {name: [values...]}}; nulls and
/// non-finite floats are JSON null, int64/uint64 values JSON integers.
void print_feather_json(const FeatherTable& t, const std::string& path, std::ostream& os);

/// "none", "lz4_frame" or "zstd".
const char* compression_name(Compression c);

}  // namespace dtcl::data::feather
