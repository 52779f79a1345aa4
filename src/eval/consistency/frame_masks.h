// One frame's map instances prepared for MapTracker's temporal matching:
// normalised to the range, rasterised as they are or warped into another
// frame by the ego motion, and matched to another frame's instances by
// mask IoU (woodfrog/maptracker, tools/tracking/cmap_utils/match_utils.py
// get_consecutive_vectors / find_matchings_iou, prepare_gt_tracks.py
// match_two_consecutive_frames).
//
// Arithmetic as theirs: the instances are held normalised in float64, a
// warp transforms them in float64 and continues in float32 (their
// `.float()`), normalises, clips to [0, 1] (so an instance that leaves
// the range is pressed onto its edge), and maps back to metres and canvas
// pixels; the frame's own instances stay float64.
//
//   NormalizedFrame a = normalize_frame(lines_per_class, grid, 1e-5);
//   auto warped = warped_masks(a, prev2curr(pa, pb), grid, polygon);
//   auto cur = current_masks(b, grid, polygon);
//   std::vector<ClassMatch> m = match_masks(warped, cur, 0.01);
#pragma once

#include <vector>

#include "core/geometry/polyline.h"
#include "eval/consistency/instance_raster.h"
#include "eval/frame_sequence.h"

namespace dtcl::eval {

/// A frame's instances per class, normalised: u = (x - origin) / (size + eps).
struct NormalizedFrame {
  std::vector<std::vector<Polyline>> per_class;
};

/// Masks per class, in the order of the frame's instances.
using ClassMasks = std::vector<std::vector<InstanceMask>>;

/// Normalises `per_class` (metres) to the grid's range. `eps`: MapTracker's
/// ground truth comes from VectorizeMap (divides by size + 1e-5), its
/// predictions from filter_vectors (divides by size: eps 0).
NormalizedFrame normalize_frame(const std::vector<std::vector<Polyline>>& per_class,
                                const RasterGrid& g, double eps);

/// The frame's own masks. `polygon[c]`: class c is drawn as a filled
/// polygon (MapTracker: label 0, ped_crossing), else as a polyline.
ClassMasks current_masks(const NormalizedFrame& f, const RasterGrid& g,
                         const std::vector<bool>& polygon);

/// The masks of `prev`'s instances warped by `prev2curr` into the current
/// frame (clipped to the range).
ClassMasks warped_masks(const NormalizedFrame& prev, const Mat4& prev2curr, const RasterGrid& g,
                        const std::vector<bool>& polygon);

/// One class's matching between source and target instances.
struct ClassMatch {
  std::vector<int> src_to_tgt;  ///< target index or -1
  std::vector<int> tgt_to_src;  ///< source index or -1
};

/// Per class: the assignment maximising the summed IoU (scipy
/// linear_sum_assignment on -IoU), keeping pairs with IoU > `iou_thresh`.
std::vector<ClassMatch> match_masks(const ClassMasks& src, const ClassMasks& tgt,
                                    double iou_thresh);

}  // namespace dtcl::eval
