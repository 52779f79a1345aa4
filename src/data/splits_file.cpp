#include "data/splits_file.h"

#include <simdjson.h>

#include "core/error.h"
#include "data/map/json_fields.h"

namespace dtcl::data {
namespace {

// The list `name` of a splits object {split: [names]}; `path` names it in
// errors ("" = the file's top level).
std::vector<std::string> find_split(simdjson::ondemand::object& obj, const std::string& file,
                                    const std::string& path, const std::string& name) {
  for (auto f : obj) {
    std::string_view k = json::take(f.unescaped_key(), file, "key");
    if (k != name) continue;
    return json::strings(json::take(f.value(), file, k), file, path + name);
  }
  DTCL_FAIL(ErrorKind::kData, file, "no split named '", path, name, "'");
}

}  // namespace

std::vector<std::string> read_split_list(const std::string& splits_file, const std::string& split,
                                         SplitScheme scheme) {
  simdjson::padded_string text;
  DTCL_CHECK(!simdjson::padded_string::load(splits_file).get(text), ErrorKind::kData, splits_file,
             "splits file not found");
  simdjson::ondemand::parser parser;
  auto doc = json::take(parser.iterate(text), splits_file, "document");
  auto obj = json::take(doc.get_object(), splits_file, "expected an object {split: [names]}");
  if (scheme == SplitScheme::kOriginal) return find_split(obj, splits_file, "", split);
  for (auto f : obj) {
    std::string_view k = json::take(f.unescaped_key(), splits_file, "key");
    if (k != "geographic") continue;
    auto geo = json::take(f.value().get_object(), splits_file,
                          "geographic: expected an object {split: [names]}");
    return find_split(geo, splits_file, "geographic.", split);
  }
  DTCL_FAIL(ErrorKind::kData, splits_file,
            "data.split_scheme geographic reads the splits file's \"geographic\" object "
            "{split: [names]}, which this file has not (a synthetic world writes one with "
            "dtcl synth --towns N, N >= 2; for Argoverse 2, tools/av2_split_lists.py converts "
            "StreamMapNet's log lists)");
}

}  // namespace dtcl::data
