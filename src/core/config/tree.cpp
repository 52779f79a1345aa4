#include "core/config/tree.h"

#include <filesystem>
#include <set>
#include <vector>

#include "core/error.h"

namespace dtcl::config {
namespace fs = std::filesystem;

namespace {

YAML::Node parse_file(const std::string& file) {
  DTCL_CHECK(fs::is_regular_file(file), ErrorKind::kConfig, file, "config file not found");
  try {
    YAML::Node n = YAML::LoadFile(file);
    if (!n || n.IsNull()) return YAML::Node(YAML::NodeType::Map);
    DTCL_CHECK(n.IsMap(), ErrorKind::kConfig, file, "expected a mapping of keys at the top level");
    return n;
  } catch (const YAML::Exception& e) {
    DTCL_FAIL(ErrorKind::kConfig, file, "YAML syntax error at line ", e.mark.line + 1, ", column ",
              e.mark.column + 1, ": ", e.msg);
  }
}

YAML::Node load_rec(const fs::path& file, std::vector<std::string>& stack) {
  const std::string canon = fs::weakly_canonical(file).string();
  for (const auto& s : stack) {
    DTCL_CHECK(s != canon, ErrorKind::kConfig, file.string(), "_base_ inheritance cycle through ",
               canon);
  }
  stack.push_back(canon);
  YAML::Node own = parse_file(file.string());
  YAML::Node merged(YAML::NodeType::Map);
  if (const YAML::Node bases = own["_base_"]) {
    std::vector<std::string> list;
    if (bases.IsScalar()) {
      list.push_back(bases.as<std::string>());
    } else if (bases.IsSequence()) {
      for (const auto& b : bases) {
        DTCL_CHECK(b.IsScalar(), ErrorKind::kConfig, file.string() + ": _base_",
                   "expected a list of file paths");
        list.push_back(b.as<std::string>());
      }
    } else {
      DTCL_FAIL(ErrorKind::kConfig, file.string() + ": _base_",
                "expected a file path or a list of file paths");
    }
    for (const auto& b : list) {
      fs::path p = fs::path(b).is_absolute() ? fs::path(b) : file.parent_path() / b;
      DTCL_CHECK(fs::is_regular_file(p), ErrorKind::kConfig, file.string() + ": _base_",
                 "base config not found: ", p.string());
      YAML::Node base = load_rec(p, stack);
      merge_into(merged, base);
    }
    own.remove("_base_");
  }
  merge_into(merged, own);
  stack.pop_back();
  return merged;
}

}  // namespace

YAML::Node load_tree(const std::string& file) {
  std::vector<std::string> stack;
  return load_rec(fs::path(file), stack);
}

void merge_into(YAML::Node& dst, const YAML::Node& src) {
  for (const auto& kv : src) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node value = kv.second;
    YAML::Node existing = dst[key];
    if (value.IsMap() && existing && existing.IsMap()) {
      merge_into(existing, value);
    } else {
      dst[key] = YAML::Clone(value);
    }
  }
}

std::pair<std::string, YAML::Node> parse_assignment(const std::string& a) {
  const auto eq = a.find('=');
  DTCL_CHECK(eq != std::string::npos && eq > 0, ErrorKind::kUsage, "--set",
             "expected key.path=value, got '", a, "'");
  const std::string key = a.substr(0, eq);
  const std::string text = a.substr(eq + 1);
  try {
    YAML::Node v = YAML::Load(text);
    if (!v || v.IsNull()) v = YAML::Node(text.empty() ? std::string() : text);
    return {key, v};
  } catch (const YAML::Exception& e) {
    DTCL_FAIL(ErrorKind::kUsage, "--set " + key, "cannot parse value '", text, "': ", e.msg);
  }
}

void set_path(YAML::Node& root, const std::string& key, const YAML::Node& value) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // yaml-cpp nodes are handles: walk by re-binding through a vector of nodes.
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    YAML::Node next = cur[parts[i]];
    if (!next || !next.IsMap()) {
      cur[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = cur[parts[i]];
    }
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace dtcl::config
