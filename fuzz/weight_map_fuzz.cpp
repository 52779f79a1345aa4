// libFuzzer target for the name tables of `dtcl convert-weights`
// (train/maptr_weight_map.h): every key of a downloaded checkpoint goes
// through match_weight_rule, and every unfilled target through
// invert_weight_rule, so both see untrusted names.
//
// Input: names separated by '\n' (a tab ends a name, as in the committed
// name lists tests/train/data/*_names.txt). For every name, format and rule:
// matching and inverting return or refuse, never crash; and they are each
// other's inverse — a source name that maps to target T is what T inverts
// to, and a target name that inverts to source S is what S maps to. (A
// kConvBiasIntoBn rule folds a conv bias into a BatchNorm mean that its own
// rule fills, so it is no name bijection and has no inverse.)
#include <cstddef>
#include <cstdint>
#include <string>

#include "weights/maptr_weight_map.h"

namespace {

using dtcl::weights::SourceFormat;
using dtcl::weights::WeightRule;

void check_name(const std::string& name) {
  for (SourceFormat f : {SourceFormat::kMapTR, SourceFormat::kMapTRv2}) {
    for (const WeightRule& rule : dtcl::weights::weight_rules(f)) {
      if (rule.transform == dtcl::weights::WeightTransform::kConvBiasIntoBn) {
        (void)dtcl::weights::match_weight_rule(rule, name);
        (void)dtcl::weights::invert_weight_rule(rule, name);
        continue;
      }
      if (auto target = dtcl::weights::match_weight_rule(rule, name); target && !target->empty()) {
        const auto back = dtcl::weights::invert_weight_rule(rule, *target);
        if (!back || *back != name) __builtin_trap();
      }
      if (auto source = dtcl::weights::invert_weight_rule(rule, name)) {
        const auto forth = dtcl::weights::match_weight_rule(rule, *source);
        if (!forth || *forth != name) __builtin_trap();
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    const size_t tab = line.find('\t');
    if (tab != std::string::npos) line.resize(tab);
    check_name(line);
    start = end + 1;
  }
  return 0;
}
