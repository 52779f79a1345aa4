// A splits file: JSON {split: [names]} naming each split's scenes (nuScenes)
// or logs (Argoverse 2), optionally with a "geographic" object of the same
// form (StreamMapNet's location-disjoint split; `dtcl synth --towns N`
// writes one). data.splits_file selects it; data.split_scheme picks the top
// level (original) or the "geographic" object.
//
//   auto logs = read_split_list("av2_geographic.json", "val", SplitScheme::kGeographic);
#pragma once

#include <string>
#include <vector>

#include "data/data_config.h"

namespace dtcl::data {

/// The names listed under `split` (the top level, or the "geographic"
/// object with SplitScheme::kGeographic); throws dtcl::Error(kData) naming
/// the file for a missing file, split or object and for a malformed list.
std::vector<std::string> read_split_list(const std::string& splits_file, const std::string& split,
                                         SplitScheme scheme);

}  // namespace dtcl::data
