// Typed config sections: YAML in, structs out, validated once.
//
// A config section is a plain struct with a `visit` method listing its fields
// and an optional `validate` for ranges and cross-field rules:
//
//   struct OptimConfig {
//     double lr = 3e-4;                 ///< base learning rate
//     std::vector<double> betas{0.9, 0.999};
//     LrSchedule schedule = LrSchedule::kCosine;   // an enum, see below
//     template <class V> void visit(V& v) {
//       v("lr", lr, "base learning rate");
//       v("betas", betas, "AdamW betas");
//       v("schedule", schedule, "cosine | step");
//     }
//     void validate(const dtcl::config::Key& k) const {
//       dtcl::config::require_above(k / "lr", lr, 0);   // "must be > 0, got -1"
//     }
//   };
//   DTCL_CONFIG_ENUM(LrSchedule, {LrSchedule::kCosine, "cosine"}, {LrSchedule::kStep, "step"})
//
// Fields may be bool, integers, floating point, std::string, enums declared
// with DTCL_CONFIG_ENUM, nested sections, and std::vector of any of these.
// Unknown keys are rejected with the full key path and the closest valid key;
// a wrong type names the key and the expected type. Modules never see YAML:
// they receive these structs (or options built from them).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/config/tree.h"
#include "core/error.h"

/// Declares the YAML names of an enum's values for config fields:
///   DTCL_CONFIG_ENUM(Kind, {Kind::kA, "a"}, {Kind::kB, "b"})
/// Place it in the enum's namespace (found by argument-dependent lookup).
#define DTCL_CONFIG_ENUM(Type, ...)                                                  \
  inline const std::vector<std::pair<Type, const char*>>& config_enum_values(Type) { \
    static const std::vector<std::pair<Type, const char*>> values = {__VA_ARGS__};   \
    return values;                                                                   \
  }

namespace dtcl::config {

/// A dotted key path used in error messages: Key("model") / "num_queries".
class Key {
 public:
  Key() = default;
  explicit Key(std::string path) : path_(std::move(path)) {}
  Key operator/(const std::string& child) const {
    return Key(path_.empty() ? child : path_ + "." + child);
  }
  const std::string& str() const { return path_; }

 private:
  std::string path_;
};

/// Throws dtcl::Error(kConfig, key, message...) unless `cond` holds.
template <typename... Args>
void require(bool cond, const Key& key, Args&&... args) {
  if (!cond) {
    throw Error(ErrorKind::kConfig, key.str(), detail::str_cat(std::forward<Args>(args)...));
  }
}

/// The range checks most fields need, their message made from the bound:
/// require_min(k / "epochs", epochs, 1) throws "must be >= 1, got 0".
template <typename T, typename L>
void require_min(const Key& key, const T& value, const L& lo) {
  require(value >= lo, key, "must be >= ", lo, ", got ", value);
}
/// Throws "must be > lo, got value" unless value > lo.
template <typename T, typename L>
void require_above(const Key& key, const T& value, const L& lo) {
  require(value > lo, key, "must be > ", lo, ", got ", value);
}

namespace detail {

struct ProbeVisitor {
  template <typename T>
  void operator()(const char*, T&, const char* = "") {}
};

template <typename T, typename = void>
struct is_section : std::false_type {};
template <typename T>
struct is_section<T, std::void_t<decltype(std::declval<T&>().visit(std::declval<ProbeVisitor&>()))>>
    : std::true_type {};

template <typename T, typename = void>
struct has_validate : std::false_type {};
template <typename T>
struct has_validate<
    T, std::void_t<decltype(std::declval<const T&>().validate(std::declval<const Key&>()))>>
    : std::true_type {};

template <typename T>
struct is_vector : std::false_type {};
template <typename T, typename A>
struct is_vector<std::vector<T, A>> : std::true_type {};

template <typename E>
std::string enum_choices() {
  std::string s;
  for (const auto& [v, name] : config_enum_values(E{})) {
    if (!s.empty()) s += ", ";
    s += name;
  }
  return s;
}

/// Closest name in `names` to `key` (the first of equally close ones), or ""
/// if none is reasonably close: within max(3, key.size() / 2) edits.
std::string closest(const std::string& key, const std::vector<std::string>& names);

/// As above with an explicit bound: the closest name within `max_distance`
/// edits (Levenshtein), or "" if there is none.
std::string closest(const std::string& key, const std::vector<std::string>& names,
                    size_t max_distance);

std::string node_text(const YAML::Node& n);

[[noreturn]] void type_error(const std::string& path, const char* expected, const YAML::Node& n);

int64_t parse_int(const YAML::Node& n, const std::string& path);
double parse_double(const YAML::Node& n, const std::string& path);
/// Shortest text that reads back as exactly `v` ("0.0003", not
/// "0.00029999999999999997"), with ".0" on integral values; .inf / .nan.
std::string format_double(double v);
bool parse_bool(const YAML::Node& n, const std::string& path);

}  // namespace detail

template <typename T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>)
    return "bool";
  else if constexpr (std::is_integral_v<T>)
    return "int";
  else if constexpr (std::is_floating_point_v<T>)
    return "float";
  else if constexpr (std::is_same_v<T, std::string>)
    return "string";
  else if constexpr (std::is_enum_v<T>)
    return "one of {" + detail::enum_choices<T>() + "}";
  else if constexpr (detail::is_vector<T>::value)
    return "list of " + type_name<typename T::value_type>();
  else
    return "section";
}

template <typename T>
void read_value(const YAML::Node& n, T& out, const std::string& path);

/// Visitor that fills a section from a YAML mapping.
class Reader {
 public:
  Reader(const YAML::Node& node, std::string path) : node_(node), path_(std::move(path)) {}

  template <typename T>
  void operator()(const char* name, T& field, const char* = "") {
    names_.emplace_back(name);
    const YAML::Node& cnode = node_;
    const YAML::Node child = cnode[name];
    if (!child.IsDefined()) return;
    read_value(child, field, path_.empty() ? std::string(name) : path_ + "." + name);
  }
  /// A key that moved: its use is an error naming where it went (`to`,
  /// relative to this section).
  void moved(const char* name, const char* to) { moved_.emplace_back(name, to); }

  /// Rejects keys the section does not declare.
  void finish() const;

 private:
  YAML::Node node_;
  std::string path_;
  std::vector<std::string> names_;
  std::vector<std::pair<std::string, std::string>> moved_;
};

template <typename T>
void read_value(const YAML::Node& n, T& out, const std::string& path) {
  if constexpr (detail::is_section<T>::value) {
    if (!n.IsMap()) detail::type_error(path, "a mapping of keys", n);
    Reader r(n, path);
    out.visit(r);
    r.finish();
  } else if constexpr (detail::is_vector<T>::value) {
    if (!n.IsSequence()) detail::type_error(path, "a list", n);
    T v;
    v.resize(n.size());
    for (size_t i = 0; i < n.size(); ++i) {
      read_value(n[i], v[i], path + "[" + std::to_string(i) + "]");
    }
    out = std::move(v);
  } else if constexpr (std::is_same_v<T, bool>) {
    out = detail::parse_bool(n, path);
  } else if constexpr (std::is_integral_v<T>) {
    const int64_t v = detail::parse_int(n, path);
    bool in_range;
    if constexpr (std::is_signed_v<T>) {
      in_range = v >= static_cast<int64_t>(std::numeric_limits<T>::min()) &&
                 v <= static_cast<int64_t>(std::numeric_limits<T>::max());
    } else {
      in_range = v >= 0 &&
                 static_cast<uint64_t>(v) <= static_cast<uint64_t>(std::numeric_limits<T>::max());
    }
    if (!in_range) detail::type_error(path, "an integer in range", n);
    out = static_cast<T>(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    out = static_cast<T>(detail::parse_double(n, path));
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!n.IsScalar()) detail::type_error(path, "a string", n);
    out = n.Scalar();
  } else if constexpr (std::is_enum_v<T>) {
    if (n.IsScalar()) {
      for (const auto& [v, name] : config_enum_values(T{})) {
        if (n.Scalar() == name) {
          out = v;
          return;
        }
      }
    }
    throw Error(ErrorKind::kConfig, path,
                "expected one of {" + detail::enum_choices<T>() + "}, got " + detail::node_text(n));
  } else {
    static_assert(sizeof(T) == 0, "unsupported config field type");
  }
}

/// Visitor that writes a section as a YAML mapping (keys in declaration order).
class Writer {
 public:
  explicit Writer(YAML::Node& node) : node_(node) {}
  template <typename T>
  void operator()(const char* name, const T& field, const char* = "") {
    node_[name] = to_node(field);
  }
  void moved(const char*, const char*) {}

  template <typename T>
  static YAML::Node to_node(const T& v) {
    if constexpr (detail::is_section<T>::value) {
      YAML::Node n(YAML::NodeType::Map);
      Writer w(n);
      const_cast<T&>(v).visit(w);
      return n;
    } else if constexpr (detail::is_vector<T>::value) {
      YAML::Node n(YAML::NodeType::Sequence);
      for (const auto& e : v) n.push_back(to_node(e));
      n.SetStyle(YAML::EmitterStyle::Flow);
      return n;
    } else if constexpr (std::is_enum_v<T>) {
      for (const auto& [e, name] : config_enum_values(T{})) {
        if (e == v) return YAML::Node(std::string(name));
      }
      return YAML::Node(std::string("?"));
    } else if constexpr (std::is_floating_point_v<T>) {
      return YAML::Node(detail::format_double(static_cast<double>(v)));
    } else {
      return YAML::Node(v);
    }
  }

 private:
  YAML::Node& node_;
};

/// One leaf key of a schema: its dotted path, type and a type checker.
struct KeyInfo {
  std::string path;
  std::string type;
  std::string doc;
  /// Throws dtcl::Error(kConfig, path) if `value` does not convert.
  std::function<void(const YAML::Node& value, const std::string& path)> check;
};

/// Visitor that lists every leaf key of a schema.
class KeyLister {
 public:
  KeyLister(std::vector<KeyInfo>& out, std::string prefix)
      : out_(out), prefix_(std::move(prefix)) {}
  template <typename T>
  void operator()(const char* name, T& field, const char* doc = "") {
    const std::string path = prefix_.empty() ? std::string(name) : prefix_ + "." + name;
    if constexpr (detail::is_section<T>::value) {
      KeyLister sub(out_, path);
      field.visit(sub);
    } else {
      out_.push_back(
          KeyInfo{path, type_name<T>(), doc, [](const YAML::Node& n, const std::string& p) {
                    T tmp{};
                    read_value(n, tmp, p);
                  }});
    }
  }
  /// A moved key: listed with type "moved" and its new place as the doc.
  void moved(const char* name, const char* to) {
    const std::string path = prefix_.empty() ? std::string(name) : prefix_ + "." + name;
    out_.push_back(
        KeyInfo{path, "moved", prefix_.empty() ? std::string(to) : prefix_ + "." + to, nullptr});
  }

 private:
  std::vector<KeyInfo>& out_;
  std::string prefix_;
};

/// Visitor that calls validate() on every section, depth first.
class Validator {
 public:
  explicit Validator(Key key) : key_(std::move(key)) {}
  template <typename T>
  void operator()(const char* name, const T& field, const char* = "") {
    run(field, key_ / name);
  }
  void moved(const char*, const char*) {}
  template <typename T>
  static void run(const T& v, const Key& key) {
    if constexpr (detail::is_section<T>::value) {
      Validator sub(key);
      const_cast<T&>(v).visit(sub);
      if constexpr (detail::has_validate<T>::value) v.validate(key);
    } else if constexpr (detail::is_vector<T>::value) {
      if constexpr (detail::is_section<typename T::value_type>::value) {
        for (size_t i = 0; i < v.size(); ++i) {
          run(v[i], Key(key.str() + "[" + std::to_string(i) + "]"));
        }
      }
    }
  }

 private:
  Key key_;
};

/// Every leaf key of section type T.
template <typename T>
std::vector<KeyInfo> list_keys() {
  std::vector<KeyInfo> keys;
  // On the heap: GCC 12 warns (-Wmaybe-uninitialized, a false positive) about
  // the strings of a large default-constructed section on the stack.
  const auto t = std::make_unique<T>();
  KeyLister lister(keys, "");
  t->visit(lister);
  return keys;
}

/// Applies "a.b.c=value" overrides to a tree. Each key must be a leaf of T's
/// schema and the value must convert to its type; errors name the key and the
/// closest valid key.
template <typename T>
void apply_overrides(YAML::Node& tree, const std::vector<std::string>& assignments) {
  if (assignments.empty()) return;
  const auto keys = list_keys<T>();
  for (const auto& a : assignments) {
    auto [key, value] = parse_assignment(a);
    const KeyInfo* info = nullptr;
    for (const auto& k : keys) {
      if (k.path == key) info = &k;
    }
    if (info && info->type == "moved") {
      throw Error(ErrorKind::kConfig, "--set " + key, "this key moved to " + info->doc);
    }
    if (!info) {
      std::vector<std::string> paths;
      for (const auto& k : keys)
        if (k.type != "moved") paths.push_back(k.path);
      const std::string best = detail::closest(key, paths);
      throw Error(ErrorKind::kConfig, "--set " + key,
                  "unknown key" + (best.empty() ? std::string() : " (did you mean " + best + "?)"));
    }
    info->check(value, key);
    set_path(tree, key, value);
  }
}

/// Converts a tree to section T, rejecting unknown keys, then validates.
template <typename T>
T from_tree(const YAML::Node& tree, const std::string& prefix = "") {
  T out{};
  read_value(tree, out, prefix);
  Validator::run(out, Key(prefix));
  return out;
}

/// The resolved config as YAML text (every key, defaults included).
template <typename T>
std::string to_yaml(const T& v) {
  YAML::Emitter em;
  em << Writer::to_node(v);
  return std::string(em.c_str()) + "\n";
}

/// Loads `file` (with `_base_`), applies overrides, converts and validates.
template <typename T>
T load(const std::string& file, const std::vector<std::string>& overrides = {}) {
  YAML::Node tree = load_tree(file);
  apply_overrides<T>(tree, overrides);
  return from_tree<T>(tree);
}

/// Loads only the subtree at `section` of `file` as T (used by tests and
/// tools that need one section); other top-level keys are ignored.
template <typename T>
T load_section(const std::string& file, const std::string& section) {
  YAML::Node tree = load_tree(file);
  const YAML::Node& ct = tree;
  const YAML::Node sub = ct[section];
  if (!sub.IsDefined()) return from_tree<T>(YAML::Node(YAML::NodeType::Map), section);
  return from_tree<T>(sub, section);
}

/// The hash written beside every resolved config, checkpoint and output.
std::string config_hash(const std::string& resolved_yaml);

}  // namespace dtcl::config
