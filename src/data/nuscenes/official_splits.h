// The official nuScenes splits, built in (used when data.splits_file is
// empty): split name → scene numbers (scene-%04d).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace dtcl::data::nusc {

/// train (700), val (150), test (150), mini_train (8), mini_val (2).
const std::map<std::string, std::vector<int>>& official_split_numbers();

}  // namespace dtcl::data::nusc
