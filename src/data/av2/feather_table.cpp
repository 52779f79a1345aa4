#include "data/av2/feather_table.h"

#include <cmath>
#include <cstring>
#include <sstream>
#include <type_traits>

#include "core/error.h"

namespace dtcl::data::feather {

const char* column_type_name(ColumnType t) {
  switch (t) {
    case ColumnType::kInt8: return "int8";
    case ColumnType::kInt16: return "int16";
    case ColumnType::kInt32: return "int32";
    case ColumnType::kInt64: return "int64";
    case ColumnType::kUInt8: return "uint8";
    case ColumnType::kUInt16: return "uint16";
    case ColumnType::kUInt32: return "uint32";
    case ColumnType::kUInt64: return "uint64";
    case ColumnType::kFloat16: return "float16";
    case ColumnType::kFloat32: return "float32";
    case ColumnType::kFloat64: return "float64";
    case ColumnType::kUtf8: return "utf8";
    case ColumnType::kBool: return "bool";
    case ColumnType::kTimestamp: return "timestamp";
  }
  return "?";
}

int column_type_width(ColumnType t) {
  switch (t) {
    case ColumnType::kInt8:
    case ColumnType::kUInt8:
    case ColumnType::kBool: return 1;
    case ColumnType::kInt16:
    case ColumnType::kUInt16:
    case ColumnType::kFloat16: return 2;
    case ColumnType::kInt32:
    case ColumnType::kUInt32:
    case ColumnType::kFloat32: return 4;
    case ColumnType::kInt64:
    case ColumnType::kUInt64:
    case ColumnType::kFloat64:
    case ColumnType::kTimestamp: return 8;
    case ColumnType::kUtf8: return 0;
  }
  return 0;
}

float half_to_float(uint16_t h) {
  uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1Fu;
  uint32_t mant = h & 0x3FFu;
  uint32_t bits;
  if (exp == 0x1F) {
    bits = sign | 0x7F800000u | (mant << 13);  // inf / nan
  } else if (exp != 0) {
    bits = sign | ((exp + 112) << 23) | (mant << 13);
  } else if (mant == 0) {
    bits = sign;
  } else {
    // Subnormal half: normalise into a float.
    int e = -1;
    do {
      ++e;
      mant <<= 1;
    } while ((mant & 0x400u) == 0);
    bits = sign | (static_cast<uint32_t>(112 - e) << 23) | ((mant & 0x3FFu) << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  uint16_t sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
  uint32_t abs = x & 0x7FFFFFFFu;
  if (abs >= 0x7F800000u) {  // inf / nan
    return static_cast<uint16_t>(sign | 0x7C00u | (abs > 0x7F800000u ? 0x200u : 0u));
  }
  if (abs >= 0x477FF000u) return static_cast<uint16_t>(sign | 0x7C00u);  // rounds to inf
  if (abs < 0x38800000u) {
    // Subnormal or zero half: scale with float arithmetic, which rounds to
    // nearest even (2^-24 is the half subnormal step).
    float a;
    std::memcpy(&a, &abs, 4);
    return static_cast<uint16_t>(sign | static_cast<uint16_t>(std::nearbyint(a * 16777216.0f)));
  }
  uint32_t mant = abs & 0x7FFFFFu;
  uint32_t exp = (abs >> 23) - 112;
  uint32_t h = (exp << 10) | (mant >> 13);
  uint32_t rest = mant & 0x1FFFu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;  // carries into exp correctly
  return static_cast<uint16_t>(sign | h);
}

bool FeatherTable::has_column(const std::string& name) const {
  for (const Column& c : columns_) {
    if (c.name == name) return true;
  }
  return false;
}

const Column& FeatherTable::get(const std::string& name) const {
  for (const Column& c : columns_) {
    if (c.name == name) return c;
  }
  std::string names;
  for (const Column& c : columns_) names += (names.empty() ? "" : ", ") + c.name;
  DTCL_FAIL(ErrorKind::kData, where_, "no column '", name, "' (columns: ", names, ")");
}

namespace {

template <class S>
S load(const Column& c, size_t i) {
  S v;
  std::memcpy(&v, c.values.data() + i * sizeof(S), sizeof(S));
  return v;
}

bool is_signed_int(ColumnType t) {
  return t == ColumnType::kInt8 || t == ColumnType::kInt16 || t == ColumnType::kInt32 ||
         t == ColumnType::kInt64 || t == ColumnType::kTimestamp;
}
bool is_unsigned_int(ColumnType t) {
  return t == ColumnType::kUInt8 || t == ColumnType::kUInt16 || t == ColumnType::kUInt32 ||
         t == ColumnType::kUInt64;
}

// Whether values of type `t` convert to T without loss.
template <class T>
bool convertible(ColumnType t) {
  const int w = column_type_width(t);
  if constexpr (std::is_same_v<T, bool>) {
    return t == ColumnType::kBool;
  } else if constexpr (std::is_same_v<T, std::string>) {
    return t == ColumnType::kUtf8;
  } else if constexpr (std::is_floating_point_v<T>) {
    // float32 holds integers up to 16 bits, float64 up to 32 bits.
    const int int_limit = sizeof(T) == 4 ? 2 : 4;
    if (t == ColumnType::kFloat16) return true;
    if (t == ColumnType::kFloat32) return true;
    if (t == ColumnType::kFloat64) return sizeof(T) == 8;
    return (is_signed_int(t) || is_unsigned_int(t)) && w <= int_limit;
  } else if constexpr (std::is_signed_v<T>) {
    return (is_signed_int(t) && w <= static_cast<int>(sizeof(T))) ||
           (is_unsigned_int(t) && w < static_cast<int>(sizeof(T)));
  } else {
    return is_unsigned_int(t) && w <= static_cast<int>(sizeof(T));
  }
}

template <class T>
const char* target_name() {
  if constexpr (std::is_same_v<T, bool>)
    return "bool";
  else if constexpr (std::is_same_v<T, std::string>)
    return "string";
  else if constexpr (std::is_same_v<T, float>)
    return "float";
  else if constexpr (std::is_same_v<T, double>)
    return "double";
  else if constexpr (std::is_same_v<T, int8_t>)
    return "int8";
  else if constexpr (std::is_same_v<T, int16_t>)
    return "int16";
  else if constexpr (std::is_same_v<T, int32_t>)
    return "int32";
  else if constexpr (std::is_same_v<T, int64_t>)
    return "int64";
  else if constexpr (std::is_same_v<T, uint8_t>)
    return "uint8";
  else if constexpr (std::is_same_v<T, uint16_t>)
    return "uint16";
  else if constexpr (std::is_same_v<T, uint32_t>)
    return "uint32";
  else
    return "uint64";
}

template <class T>
T numeric_at(const Column& c, size_t i) {
  switch (c.type) {
    case ColumnType::kInt8: return static_cast<T>(load<int8_t>(c, i));
    case ColumnType::kInt16: return static_cast<T>(load<int16_t>(c, i));
    case ColumnType::kInt32: return static_cast<T>(load<int32_t>(c, i));
    case ColumnType::kInt64:
    case ColumnType::kTimestamp: return static_cast<T>(load<int64_t>(c, i));
    case ColumnType::kUInt8: return static_cast<T>(load<uint8_t>(c, i));
    case ColumnType::kUInt16: return static_cast<T>(load<uint16_t>(c, i));
    case ColumnType::kUInt32: return static_cast<T>(load<uint32_t>(c, i));
    case ColumnType::kUInt64: return static_cast<T>(load<uint64_t>(c, i));
    case ColumnType::kFloat16: return static_cast<T>(half_to_float(load<uint16_t>(c, i)));
    case ColumnType::kFloat32: return static_cast<T>(load<float>(c, i));
    case ColumnType::kFloat64: return static_cast<T>(load<double>(c, i));
    default: return T{};
  }
}

}  // namespace

template <class T>
std::vector<T> FeatherTable::column(const std::string& name) const {
  const Column& c = get(name);
  DTCL_CHECK(convertible<T>(c.type), ErrorKind::kData, where_, "column '", name, "' is ",
             column_type_name(c.type), ", cannot be read as ", target_name<T>());
  size_t n = static_cast<size_t>(num_rows_);
  std::vector<T> out(n);
  for (size_t i = 0; i < n; ++i) {
    if (!c.is_valid(static_cast<int64_t>(i))) continue;
    if constexpr (std::is_same_v<T, bool>) {
      out[i] = c.values[i] != 0;
    } else if constexpr (std::is_same_v<T, std::string>) {
      out[i].assign(reinterpret_cast<const char*>(c.values.data()) + c.offsets[i],
                    static_cast<size_t>(c.offsets[i + 1] - c.offsets[i]));
    } else {
      // Numeric columns are converted below, one type switch per column.
      break;
    }
  }
  if constexpr (!std::is_same_v<T, bool> && !std::is_same_v<T, std::string>) {
    auto convert = [&](auto tag) {
      using S = decltype(tag);
      const uint8_t* src = c.values.data();
      for (size_t i = 0; i < n; ++i) {
        S v;
        std::memcpy(&v, src + i * sizeof(S), sizeof(S));
        if constexpr (std::is_same_v<S, uint16_t>) {
          out[i] =
              c.type == ColumnType::kFloat16 ? static_cast<T>(half_to_float(v)) : static_cast<T>(v);
        } else {
          out[i] = static_cast<T>(v);
        }
      }
    };
    switch (c.type) {
      case ColumnType::kInt8: convert(int8_t{}); break;
      case ColumnType::kInt16: convert(int16_t{}); break;
      case ColumnType::kInt32: convert(int32_t{}); break;
      case ColumnType::kInt64:
      case ColumnType::kTimestamp: convert(int64_t{}); break;
      case ColumnType::kUInt8: convert(uint8_t{}); break;
      case ColumnType::kUInt16:
      case ColumnType::kFloat16: convert(uint16_t{}); break;
      case ColumnType::kUInt32: convert(uint32_t{}); break;
      case ColumnType::kUInt64: convert(uint64_t{}); break;
      case ColumnType::kFloat32: convert(float{}); break;
      case ColumnType::kFloat64: convert(double{}); break;
      default: break;
    }
    // Nulls read as 0 (Arrow leaves their slots undefined).
    if (!c.validity.empty()) {
      for (size_t i = 0; i < n; ++i) {
        if (!c.validity[i]) out[i] = T{};
      }
    }
  }
  return out;
}

template std::vector<int8_t> FeatherTable::column<int8_t>(const std::string&) const;
template std::vector<int16_t> FeatherTable::column<int16_t>(const std::string&) const;
template std::vector<int32_t> FeatherTable::column<int32_t>(const std::string&) const;
template std::vector<int64_t> FeatherTable::column<int64_t>(const std::string&) const;
template std::vector<uint8_t> FeatherTable::column<uint8_t>(const std::string&) const;
template std::vector<uint16_t> FeatherTable::column<uint16_t>(const std::string&) const;
template std::vector<uint32_t> FeatherTable::column<uint32_t>(const std::string&) const;
template std::vector<uint64_t> FeatherTable::column<uint64_t>(const std::string&) const;
template std::vector<float> FeatherTable::column<float>(const std::string&) const;
template std::vector<double> FeatherTable::column<double>(const std::string&) const;
template std::vector<bool> FeatherTable::column<bool>(const std::string&) const;
template std::vector<std::string> FeatherTable::column<std::string>(const std::string&) const;

std::string FeatherTable::format_value(const Column& c, int64_t row) const {
  if (!c.is_valid(row)) return "null";
  size_t i = static_cast<size_t>(row);
  std::ostringstream os;
  os.precision(17);
  switch (c.type) {
    case ColumnType::kUtf8:
      return std::string(reinterpret_cast<const char*>(c.values.data()) + c.offsets[i],
                         static_cast<size_t>(c.offsets[i + 1] - c.offsets[i]));
    case ColumnType::kBool: return c.values[i] ? "true" : "false";
    case ColumnType::kFloat16:
    case ColumnType::kFloat32:
      os.precision(9);
      os << numeric_at<double>(c, i);
      break;
    case ColumnType::kFloat64: os << numeric_at<double>(c, i); break;
    case ColumnType::kUInt64: os << numeric_at<uint64_t>(c, i); break;
    default: os << numeric_at<int64_t>(c, i); break;
  }
  return os.str();
}

}  // namespace dtcl::data::feather
