#include "data/av2/feather_inspect.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <vector>

namespace dtcl::data::feather {

const char* compression_name(Compression c) {
  switch (c) {
    case Compression::kNone: return "none";
    case Compression::kLz4Frame: return "lz4_frame";
    case Compression::kZstd: return "zstd";
  }
  return "?";
}

void print_feather_summary(const FeatherTable& t, const std::string& path, int rows,
                           std::ostream& os) {
  os << path << "\n"
     << "  rows " << t.num_rows() << ", record batches " << t.num_batches() << ", compression "
     << compression_name(t.compression()) << "\n"
     << "  schema (" << t.columns().size() << " columns):\n";
  size_t name_w = 4;
  for (const Column& c : t.columns()) name_w = std::max(name_w, c.name.size());
  for (const Column& c : t.columns()) {
    os << "    " << std::left << std::setw(static_cast<int>(name_w)) << c.name << "  "
       << column_type_name(c.type);
    if (c.null_count > 0) os << "  (" << c.null_count << " nulls)";
    os << "\n";
  }
  int64_t n = std::min<int64_t>(std::max(rows, 0), t.num_rows());
  if (n == 0 || t.columns().empty()) return;
  // Cells are formatted first so each column gets its own width.
  std::vector<std::vector<std::string>> cells(t.columns().size());
  std::vector<size_t> width(t.columns().size());
  for (size_t c = 0; c < t.columns().size(); ++c) {
    const Column& col = t.columns()[c];
    width[c] = col.name.size();
    for (int64_t r = 0; r < n; ++r) {
      cells[c].push_back(t.format_value(col, r));
      width[c] = std::max(width[c], cells[c].back().size());
    }
  }
  os << std::right << "  first " << n << " rows:\n    ";
  for (size_t c = 0; c < cells.size(); ++c) {
    os << std::setw(static_cast<int>(width[c])) << t.columns()[c].name
       << (c + 1 < cells.size() ? "  " : "\n");
  }
  for (int64_t r = 0; r < n; ++r) {
    os << "    ";
    for (size_t c = 0; c < cells.size(); ++c) {
      os << std::setw(static_cast<int>(width[c])) << cells[c][static_cast<size_t>(r)]
         << (c + 1 < cells.size() ? "  " : "\n");
    }
  }
}

void print_feather_json(const FeatherTable& t, const std::string& path, std::ostream& os) {
  nlohmann::ordered_json j;
  j["file"] = path;
  j["num_rows"] = t.num_rows();
  j["num_batches"] = t.num_batches();
  j["compression"] = compression_name(t.compression());
  j["schema"] = nlohmann::ordered_json::array();
  nlohmann::ordered_json cols = nlohmann::ordered_json::object();
  for (const Column& c : t.columns()) {
    j["schema"].push_back(
        {{"name", c.name}, {"type", column_type_name(c.type)}, {"null_count", c.null_count}});
    nlohmann::ordered_json values = nlohmann::ordered_json::array();
    auto fill = [&](auto vec) {
      for (size_t i = 0; i < vec.size(); ++i) {
        if (!c.is_valid(static_cast<int64_t>(i))) {
          values.push_back(nullptr);
        } else if constexpr (std::is_floating_point_v<typename decltype(vec)::value_type>) {
          if (std::isfinite(vec[i]))
            values.push_back(vec[i]);
          else
            values.push_back(nullptr);
        } else {
          values.push_back(static_cast<typename decltype(vec)::value_type>(vec[i]));
        }
      }
    };
    switch (c.type) {
      case ColumnType::kUtf8: fill(t.column<std::string>(c.name)); break;
      case ColumnType::kBool: fill(t.column<bool>(c.name)); break;
      case ColumnType::kFloat16:
      case ColumnType::kFloat32: fill(t.column<float>(c.name)); break;
      case ColumnType::kFloat64: fill(t.column<double>(c.name)); break;
      case ColumnType::kUInt8:
      case ColumnType::kUInt16:
      case ColumnType::kUInt32:
      case ColumnType::kUInt64: fill(t.column<uint64_t>(c.name)); break;
      default: fill(t.column<int64_t>(c.name)); break;
    }
    cols[c.name] = std::move(values);
  }
  j["columns"] = std::move(cols);
  os << j.dump() << "\n";
}

}  // namespace dtcl::data::feather
