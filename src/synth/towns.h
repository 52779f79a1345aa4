// The towns of the synthetic world: separate road networks, each its own
// map location, as nuScenes' scenes come from four cities. One town by
// default (location synth-town, the world of every earlier version); with
// `dtcl synth --towns N` (N >= 2) scene s is driven in town s mod N, and the
// geographic split puts whole towns in val, so train and val share no road
// (StreamMapNet's location-disjoint split; data.split_scheme: geographic).
//
//   World w = build_town(seed, /*town=*/1, /*towns=*/3, /*scenes=*/12);  // synth-town-2
//   SceneSplit g = geographic_split(/*scenes=*/12, /*towns=*/3);         // val = town 3's scenes
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "synth/road_network.h"
#include "synth/synth_options.h"

namespace dtcl::synth {

/// The seed of town `town`'s road network and map tokens: the dataset seed
/// itself for a one-town world.
uint64_t town_seed(uint64_t seed, int town, int towns);

/// The town scene `scene` (0-based) is driven in.
int town_of_scene(int scene, int towns);

/// Scenes driven in each town: ceil(scenes / towns) for the first ones.
int scenes_in_town(int town, int scenes, int towns);

/// Town `town` (0 <= town < towns) of a world of `scenes` scenes: its road
/// network, sized for its scenes (world_nodes_for), and its location:
/// "synth-town" alone, else "synth-town-<town + 1>".
World build_town(uint64_t seed, int town, int towns, int scenes);

/// Scene indices (0-based) of the two splits.
struct SceneSplit {
  std::vector<int> train, val;
};

/// The geographic split of `scenes` scenes over `towns` (>= 2) towns: the
/// val towns are every fifth town (town 5, 10, ...; with fewer than 5 towns
/// the last one), as val_scene_indices picks scenes; their scenes are val,
/// all others train.
SceneSplit geographic_split(int scenes, int towns);

/// The "geographic" object of a world's splits.json, {source, train, val},
/// for o.scenes scenes over o.towns (>= 2) towns; names[s] names scene s (a
/// nuScenes scene name, an Argoverse 2 log id). Sets the split's sizes in
/// `st`.
nlohmann::json geographic_splits_json(const SynthOptions& o, const std::vector<std::string>& names,
                                      SynthStats& st);

}  // namespace dtcl::synth
