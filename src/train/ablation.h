// Ablation grids (`dtcl ablate CONFIG --grid GRID.yaml`): a list of named
// variants, each a set of `--set` overrides on top of the base config; every
// variant is trained and evaluated and the results are collected into a
// Markdown and a JSON table (AP per class, mAP, FPS).
//
//   # configs/ablation/modules.yaml
//   name: modules
//   description: module ablation (paper Table IV)
//   variants:
//     - {name: baseline, set: [model.vppsm.enabled=false, loss.aifcl.enabled=false]}
//     - {name: +VPPSM,   set: [loss.aifcl.enabled=false]}
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/config/schema.h"

namespace dtcl::train {

struct AblationVariant {
  std::string name;
  std::vector<std::string> set;  ///< "key=value" overrides

  template <class V>
  void visit(V& v) {
    v("name", name, "row name in the table");
    v("set", set, "key=value overrides of this variant");
  }
  void validate(const config::Key& k) const {
    config::require(!name.empty(), k / "name", "must not be empty");
  }
};

struct AblationGrid {
  std::string name = "ablation";
  std::string description;
  std::vector<AblationVariant> variants;

  template <class V>
  void visit(V& v) {
    v("name", name, "grid name (output folder)");
    v("description", description, "what the table shows");
    v("variants", variants, "named override sets");
  }
  void validate(const config::Key& k) const;
};

/// Loads and validates a grid file (names unique, at least one variant).
AblationGrid load_ablation_grid(const std::string& path);

/// One row: the variant and its evaluation record ({"mAP", "AP": {class:
/// value}, "fps"}, or {"error": text} when the variant failed).
struct AblationRow {
  std::string variant;
  std::vector<std::string> set;
  nlohmann::json result;
};

/// The Markdown table: | variant | AP <class>... | mAP | FPS | with values
/// ×100 to one decimal as in the paper ("—" when missing or failed).
std::string ablation_markdown(const AblationGrid& grid, const std::vector<std::string>& classes,
                              const std::vector<AblationRow>& rows);
nlohmann::json ablation_json(const AblationGrid& grid, const std::vector<AblationRow>& rows);

}  // namespace dtcl::train
