#include "train/ablation.h"

#include <cstdio>
#include <set>

#include "core/error.h"

namespace dtcl::train {

void AblationGrid::validate(const config::Key& k) const {
  config::require(!variants.empty(), k / "variants", "needs at least one variant");
  std::set<std::string> seen;
  for (size_t i = 0; i < variants.size(); ++i) {
    config::require(seen.insert(variants[i].name).second,
                    k / ("variants[" + std::to_string(i) + "]") / "name",
                    "duplicate variant name '", variants[i].name, "'");
  }
}

AblationGrid load_ablation_grid(const std::string& path) {
  return config::load<AblationGrid>(path, {});
}

namespace {

std::string pct(const nlohmann::json& v) {
  if (!v.is_number()) return "—";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", 100.0 * v.get<double>());
  return buf;
}

}  // namespace

std::string ablation_markdown(const AblationGrid& grid, const std::vector<std::string>& classes,
                              const std::vector<AblationRow>& rows) {
  std::string md = "## " + grid.name + "\n\n";
  if (!grid.description.empty()) md += grid.description + "\n\n";
  md += "| variant |";
  for (const auto& c : classes) md += " AP " + c + " |";
  md += " mAP | FPS |\n|---|";
  for (size_t i = 0; i < classes.size(); ++i) md += "---:|";
  md += "---:|---:|\n";
  for (const auto& r : rows) {
    md += "| " + r.variant + " |";
    const nlohmann::json ap = r.result.contains("AP") ? r.result["AP"] : nlohmann::json::object();
    for (const auto& c : classes) md += " " + pct(ap.contains(c) ? ap[c] : nlohmann::json()) + " |";
    md += " " + pct(r.result.contains("mAP") ? r.result["mAP"] : nlohmann::json()) + " |";
    if (r.result.contains("fps") && r.result["fps"].is_number()) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.2f", r.result["fps"].get<double>());
      md += std::string(" ") + buf + " |\n";
    } else {
      md += " — |\n";
    }
  }
  bool any_error = false;
  for (const auto& r : rows) any_error = any_error || r.result.contains("error");
  if (any_error) {
    md += "\nFailed variants:\n";
    for (const auto& r : rows) {
      if (r.result.contains("error")) {
        md += "- " + r.variant + ": " + r.result["error"].get<std::string>() + "\n";
      }
    }
  }
  return md;
}

nlohmann::json ablation_json(const AblationGrid& grid, const std::vector<AblationRow>& rows) {
  nlohmann::json j = {
      {"grid", grid.name}, {"description", grid.description}, {"rows", nlohmann::json::array()}};
  for (const auto& r : rows) {
    j["rows"].push_back({{"variant", r.variant}, {"set", r.set}, {"result", r.result}});
  }
  return j;
}

}  // namespace dtcl::train
