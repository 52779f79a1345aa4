// Writes a World as a nuScenes map expansion (version 1.3, data.md §2):
// every list layer and both dict layers present; nodes shared between
// records (deduplicated on the 1 mm grid), lines for the road / lane
// dividers and lane edges, polygons for road segments, lanes, crossings,
// walkways and stop lines, one drivable_area over all road segments.
//
//   std::string json = map_expansion_json(world, seed);
//   io::write_file_atomic(root + "/maps/expansion/" + world.location + ".json", json);
#pragma once

#include <cstdint>
#include <string>

#include "synth/road_network.h"

namespace dtcl::synth {

/// The map-expansion JSON text of `world`. Tokens are UUID-style hashes of
/// `seed` and the record, so the file is identical for a seed.
std::string map_expansion_json(const World& world, uint64_t seed);

}  // namespace dtcl::synth
