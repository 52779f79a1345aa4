// StreamMapNet / MapTracker result files (`submission_vector.json`), read
// and written, so their results are scored by our evaluator (mAP and
// C-mAP) and ours by their tools.
//
// Their format (StreamMapNet / MapTracker BaseMapDataset.format_results):
//   {"meta": {"use_camera": true, ..., "output_format": "vector"},
//    "results": {TOKEN: {"vectors": [[[x, y], ...], ...], "scores": [s, ...],
//                        "labels": [l, ...], ...}, ...}}
// Conventions, from their code:
// * labels: cat2id = {ped_crossing: 0, divider: 1, boundary: 2} (their
//   nuScenes and Argoverse 2 configs); we map by class name.
// * coordinates: metres in their ego frame, x forward, y left (roi_size
//   (60, 30): x in [-30, 30], y in [-15, 15]); the vectors are written
//   denormalised (vector * (roi_size + 1e-5) + origin).
// Our nuScenes model frame is MapTR's LiDAR frame (x right, y forward); a
// range longer along y than x is turned (theirs x = ours y, theirs y =
// -ours x) on the way out and back on the way in. Only the axes are turned:
// the LiDAR sits ~1 m from the ego origin on nuScenes, and our GT is in the
// LiDAR frame, so that offset is not applied (a file converted from theirs
// is scored against GT in their frame only if the GT file is too).
// Files we write may carry each vector's track identity as
// "global_ids" (MapTracker's name for them); their tools ignore it.
//
//   ResultsFile r = read_submission_vector("submission_vector.json", classes, range);
//   write_submission_vector("out.json", r, classes, range);
#pragma once

#include <array>
#include <string>
#include <vector>

#include "eval/map_json.h"

namespace dtcl::eval {

/// Their class ids by name (StreamMapNet / MapTracker cat2id).
const std::vector<std::string>& submission_class_names();

/// Reads a submission_vector.json into our convention: labels index
/// `class_names` (a class of theirs not among them gets label -1), points
/// turned into the frame of `range` ([xmin, ymin, xmax, ymax]). Throws
/// dtcl::Error(kIo / kData, path) naming the token and key on bad input.
ResultsFile read_submission_vector(const std::string& path,
                                   const std::vector<std::string>& class_names,
                                   const std::array<double, 4>& range);

/// Writes `results` (labels index `class_names`, points in the frame of
/// `range`) as a submission_vector.json (atomically). A class they do not
/// have throws dtcl::Error(kData).
void write_submission_vector(const std::string& path, const ResultsFile& results,
                             const std::vector<std::string>& class_names,
                             const std::array<double, 4>& range);

/// True when `range` is taken as x right / y forward (longer along y) and
/// points are turned between the two conventions.
bool turns_to_ego_axes(const std::array<double, 4>& range);

}  // namespace dtcl::eval
