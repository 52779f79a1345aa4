// Argoverse 2 vector ground truth in the ego frame (x forward, y left),
// MapTR's rules (main branch, `CustomAV2LocalMapDataset`; data.md §4.6):
//   divider      — lane boundaries with a painted mark (type != NONE),
//                  clipped, to ego, unary_union + repeated linemerge;
//   ped_crossing — each crossing polygon (edge1/edge2), valid only, clipped,
//                  to ego, no union; exterior CW, holes CCW, ring ∩ the box
//                  enlarged by 0.2 m;
//   boundary     — drivable-area polygons, valid only, clipped, to ego,
//                  union; exterior CW, holes CCW, ∩ the box shrunk by 0.2 m.
// Clipping happens in the city frame against the patch rotated by the ego
// yaw; each vertex then goes through the full 3-D inverse ego pose (z taken
// from the map element at that position), keeping x, y.
//
//   Av2Map m = read_av2_map(path);
//   std::vector<MapInstance> gt = extract_av2_gt(m, ego2city, opt);
#pragma once

#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "core/geometry/pose.h"
#include "data/av2/av2_map.h"

namespace dtcl::data::av2 {

struct Av2GtOptions {
  /// Model-frame range [xmin, ymin, xmax, ymax] (metres), centred on the ego.
  std::vector<double> range{-30.0, -15.0, 30.0, 15.0};
  /// Class names in label order; known: divider, ped_crossing, boundary.
  /// Other names get no instances.
  std::vector<std::string> classes{"divider", "ped_crossing", "boundary"};
};

/// Ground-truth instances (raw clipped vertices, ego frame) for the ego
/// pose `ego2city`. Labels index `opt.classes`; instances come class by
/// class in that order.
std::vector<MapInstance> extract_av2_gt(const Av2Map& map, const Pose3& ego2city,
                                        const Av2GtOptions& opt = {});

}  // namespace dtcl::data::av2
