// Ground truth of a whole split, computed in parallel, and its export in
// MapTR's annotation format (eval.md §1, `_format_gt`):
//   {"GTs": [{"sample_token": "...", "vectors": [{"pts": [[x, y], ...],
//     "pts_num": N, "cls_name": "divider", "type": 0}, ...]}, ...]}
// with each instance's raw clipped vertices in the model frame (metres),
// plus each sample's "scene_token" and "model2global" pose ({"rotation":
// 3 x 3 rows, "translation": 3}) for C-mAP (eval/map_json.h).
// Works for any data::Dataset.
//
//   auto gts = collect_gt(*ds, /*threads=*/2, &bar);
//   io::write_file_atomic("gt.json", gt_annotations_json(gts, ds->class_names()));
#pragma once

#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "core/geometry/pose.h"
#include "core/progress.h"
#include "data/dataset.h"

namespace dtcl::data {

struct SampleGt {
  std::string token;
  std::vector<MapInstance> gt;
  std::string scene;   ///< FrameInfo::scene
  Pose3 model2global;  ///< ego2global · model2ego
};

/// The vector GT of every sample of `ds`, in dataset order, computed by
/// `threads` threads (>= 1). `progress` (may be null) advances per sample.
/// A sample that throws rethrows here (the error of the first failing sample,
/// naming its token, whatever the thread count).
std::vector<SampleGt> collect_gt(const Dataset& ds, int threads, Progress* progress);

/// MapTR annotation JSON of `gts` (class names index the labels).
std::string gt_annotations_json(const std::vector<SampleGt>& gts,
                                const std::vector<std::string>& class_names);

/// Instances per class (size = class_names.size()).
std::vector<int64_t> count_per_class(const std::vector<SampleGt>& gts, size_t num_classes);

}  // namespace dtcl::data
