#include "synth/towns.h"

#include <algorithm>

#include "core/error.h"
#include "synth/synth_random.h"

namespace dtcl::synth {

uint64_t town_seed(uint64_t seed, int town, int towns) {
  return towns == 1 ? seed : mix(seed, 0x70e7, static_cast<uint64_t>(town));
}

int town_of_scene(int scene, int towns) { return scene % towns; }

int scenes_in_town(int town, int scenes, int towns) {
  return scenes / towns + (town < scenes % towns ? 1 : 0);
}

World build_town(uint64_t seed, int town, int towns, int scenes) {
  const int own = std::max(1, scenes_in_town(town, scenes, towns));
  World w = build_world(town_seed(seed, town, towns), world_nodes_for(own));
  if (towns > 1) w.location = "synth-town-" + std::to_string(town + 1);
  return w;
}

SceneSplit geographic_split(int scenes, int towns) {
  DTCL_CHECK(towns >= 2 && towns <= scenes, ErrorKind::kUsage, "--towns",
             "a geographic split needs 2 to ", scenes, " towns (one scene each at least), got ",
             towns);
  const std::vector<int> val_towns = val_scene_indices(towns);
  SceneSplit out;
  for (int s = 0; s < scenes; ++s) {
    const int t = town_of_scene(s, towns);
    const bool val = std::find(val_towns.begin(), val_towns.end(), t) != val_towns.end();
    (val ? out.val : out.train).push_back(s);
  }
  return out;
}

nlohmann::json geographic_splits_json(const SynthOptions& o, const std::vector<std::string>& names,
                                      SynthStats& st) {
  const SceneSplit g = geographic_split(o.scenes, o.towns);
  nlohmann::json train = nlohmann::json::array(), val = nlohmann::json::array();
  for (int s : g.train) train.push_back(names.at(static_cast<size_t>(s)));
  for (int s : g.val) val.push_back(names.at(static_cast<size_t>(s)));
  st.geographic_train_scenes = static_cast<int>(g.train.size());
  st.geographic_val_scenes = static_cast<int>(g.val.size());
  return {{"source", "dtcl synth --towns " + std::to_string(o.towns) +
                         ": scene s in town s mod towns, every fifth town (else the last) in val"},
          {"train", train},
          {"val", val}};
}

}  // namespace dtcl::synth
