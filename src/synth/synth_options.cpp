#include "synth/synth_options.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel_for.h"

namespace dtcl::synth {

OutputFormat parse_format(const std::string& name) {
  if (name == "nuscenes") return OutputFormat::kNuscenes;
  if (name == "av2") return OutputFormat::kAv2;
  DTCL_FAIL(ErrorKind::kUsage, "--format", "expected nuscenes | av2, got '", name, "'");
}

std::string config_yaml_head(const SynthOptions& o, const std::string& root) {
  const std::string towns = o.towns > 1 ? " in " + std::to_string(o.towns) + " towns" : "";
  std::string yaml = "# Written by dtcl synth (seed " + std::to_string(o.seed) + ", " +
                     std::to_string(o.scenes) + " scenes" + towns + ", size " + size_name(o.size) +
                     ").\n";
  yaml += "_base_: " + o.base_config + "\n";
  yaml += "data:\n";
  yaml += "  root: " + root + "\n";
  return yaml;
}

int render_threads(const SynthOptions& o) { return worker_threads(o.threads); }

std::vector<int> val_scene_indices(int scenes) {
  std::vector<int> out;
  for (int i = 4; i < scenes; i += 5) out.push_back(i);
  if (out.empty()) out.push_back(scenes - 1);
  return out;
}

int world_nodes_for(int scenes) {
  return std::clamp(static_cast<int>(std::ceil(std::sqrt(scenes / 2.0))) + 2, 3, 8);
}

}  // namespace dtcl::synth
