// StreamMapNet's geographically disjoint nuScenes split, built in (used when
// data.split_scheme is geographic): split name → scene numbers (scene-%04d).
// Source and counts: data/splits/README.md.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace dtcl::data::nusc {

/// train (698 scenes) and val (148 scenes), disjoint.
const std::map<std::string, std::vector<int>>& geographic_split_numbers();

}  // namespace dtcl::data::nusc
