// Config files as YAML trees: `_base_` inheritance and `--set` overrides.
//
// A config file may start with
//   _base_: [../_base_/model_dtcl_b.yaml, ../_base_/data_nusc.yaml]
// (a string or a list, paths relative to the file). Bases are merged in
// order, then the file itself: mappings merge key by key, every other value
// (scalars, lists) replaces what came before. Cycles are an error.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace dtcl::config {

/// Loads `file` with its `_base_` chain resolved; throws dtcl::Error(kConfig)
/// naming the file for a missing file, a YAML syntax error or a cycle.
YAML::Node load_tree(const std::string& file);

/// Deep-merges `src` into `dst` (mappings merge, other values replace).
void merge_into(YAML::Node& dst, const YAML::Node& src);

/// Splits "a.b.c=value" into key path and value node (the value is parsed
/// as YAML, so "[1, 2]" is a list and "1e-3" a number). Throws kUsage.
std::pair<std::string, YAML::Node> parse_assignment(const std::string& assignment);

/// Sets `key` (dotted path) in `root` to `value`, creating mappings.
void set_path(YAML::Node& root, const std::string& key, const YAML::Node& value);

/// Levenshtein edit distance, for "did you mean" suggestions.
size_t edit_distance(const std::string& a, const std::string& b);

}  // namespace dtcl::config
