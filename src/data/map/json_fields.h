// Small helpers over simdjson's On-Demand API for the dataset readers: read
// numbers that may be integers or floats, strings, number arrays, and turn
// simdjson errors into dtcl::Error naming the file. Internal to src/data.
#pragma once

#include <simdjson.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace dtcl::data::json {

using simdjson::ondemand::value;

/// Throws dtcl::Error(kData, where, "malformed JSON (<what>): <simdjson text>").
[[noreturn]] inline void fail(simdjson::error_code e, const std::string& where,
                              std::string_view what) {
  DTCL_FAIL(ErrorKind::kData, where, "malformed JSON (", what, "): ", simdjson::error_message(e));
}

template <class T>
T take(simdjson::simdjson_result<T>&& r, const std::string& where, std::string_view what) {
  T out;
  const simdjson::error_code e = std::move(r).get(out);
  if (e) fail(e, where, what);
  return out;
}

inline bool is_null(value& v) {
  bool n = false;
  return !v.is_null().get(n) && n;
}

/// A string field; null → "".
inline std::string str(value v, const std::string& where, std::string_view key) {
  if (is_null(v)) return {};
  return std::string(take(v.get_string(), where, key));
}

/// A number that may be written as an integer or a float.
inline double number(value v, const std::string& where, std::string_view key) {
  return take(v.get_double(), where, key);
}

/// An integer that may be written as a float (Lyft timestamps).
inline int64_t integer(value v, const std::string& where, std::string_view key) {
  simdjson::ondemand::number_type t;
  if (v.get_number_type().get(t)) fail(simdjson::INCORRECT_TYPE, where, key);
  if (t == simdjson::ondemand::number_type::floating_point_number)
    return static_cast<int64_t>(std::llround(take(v.get_double(), where, key)));
  if (t == simdjson::ondemand::number_type::unsigned_integer)
    return static_cast<int64_t>(take(v.get_uint64(), where, key));
  return take(v.get_int64(), where, key);
}

inline bool boolean(value v, const std::string& where, std::string_view key) {
  return take(v.get_bool(), where, key);
}

/// A flat array of numbers (nested arrays are flattened, e.g. a 3×3 K).
inline void numbers(value v, std::vector<double>& out, const std::string& where,
                    std::string_view key) {
  simdjson::ondemand::array arr = take(v.get_array(), where, key);
  for (auto el : arr) {
    value x = take(std::move(el), where, key);
    simdjson::ondemand::json_type t = take(x.type(), where, key);
    if (t == simdjson::ondemand::json_type::array) {
      numbers(x, out, where, key);
    } else {
      out.push_back(number(x, where, key));
    }
  }
}

/// An array of strings.
inline std::vector<std::string> strings(value v, const std::string& where, std::string_view key) {
  std::vector<std::string> out;
  simdjson::ondemand::array arr = take(v.get_array(), where, key);
  for (auto el : arr) out.emplace_back(take(std::move(el).get_string(), where, key));
  return out;
}

}  // namespace dtcl::data::json
