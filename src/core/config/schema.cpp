#include "core/config/schema.h"

#include <charconv>
#include <cmath>

#include <algorithm>

#include "core/hash.h"

namespace dtcl::config {
namespace detail {

std::string closest(const std::string& key, const std::vector<std::string>& names,
                    size_t max_distance) {
  std::string best;
  size_t best_d = std::numeric_limits<size_t>::max();
  for (const auto& n : names) {
    const size_t d = edit_distance(key, n);
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  if (best.empty() || best_d > max_distance) return "";
  return best;
}

std::string closest(const std::string& key, const std::vector<std::string>& names) {
  // Suggest only when the edit is small relative to the key.
  return closest(key, names, std::max<size_t>(3, key.size() / 2));
}

std::string node_text(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "null";
}

void type_error(const std::string& path, const char* expected, const YAML::Node& n) {
  throw Error(ErrorKind::kConfig, path,
              std::string("expected ") + expected + ", got " + node_text(n));
}

int64_t parse_int(const YAML::Node& n, const std::string& path) {
  if (!n.IsScalar()) type_error(path, "an integer", n);
  const std::string& s = n.Scalar();
  try {
    size_t pos = 0;
    const long long v = std::stoll(s, &pos, 10);
    if (pos == s.size()) return v;
  } catch (...) {
  }
  type_error(path, "an integer", n);
}

std::string format_double(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  // Fixed notation for everyday magnitudes (0.0003, 35.0), exponent form
  // outside them; either way the shortest digits that read back as v.
  const double a = std::abs(v);
  const bool fixed = a == 0.0 || (a >= 1e-5 && a < 1e16);
  char buf[400];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v,
                                 fixed ? std::chars_format::fixed : std::chars_format::scientific);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

double parse_double(const YAML::Node& n, const std::string& path) {
  if (!n.IsScalar()) type_error(path, "a number", n);
  const std::string& s = n.Scalar();
  if (s == ".inf" || s == "inf") return std::numeric_limits<double>::infinity();
  if (s == "-.inf" || s == "-inf") return -std::numeric_limits<double>::infinity();
  try {
    size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos == s.size()) return v;
  } catch (...) {
  }
  type_error(path, "a number", n);
}

bool parse_bool(const YAML::Node& n, const std::string& path) {
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  type_error(path, "true or false", n);
}

}  // namespace detail

void Reader::finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (std::find(names_.begin(), names_.end(), key) != names_.end()) continue;
    const std::string full = path_.empty() ? key : path_ + "." + key;
    for (const auto& [old_name, to] : moved_) {
      if (old_name == key) {
        throw Error(ErrorKind::kConfig, full,
                    "this key moved to " + (path_.empty() ? to : path_ + "." + to));
      }
    }
    const std::string best = detail::closest(key, names_);
    throw Error(ErrorKind::kConfig, full,
                "unknown key" +
                    (best.empty()
                         ? std::string()
                         : " (did you mean " + (path_.empty() ? best : path_ + "." + best) + "?)"));
  }
}

std::string config_hash(const std::string& resolved_yaml) { return hash_hex(resolved_yaml); }

}  // namespace dtcl::config
