// MapTR's vector file formats, read and written, so our evaluator scores the
// Python frameworks' outputs and theirs can read ours.
//
// GT (`dtcl gt`, MapTR's nuscenes_map_anns_val.json):
//   {"GTs": [{"sample_token": T, "vectors": [{"pts": [[x, y], ...],
//             "pts_num": n, "cls_name": "divider", "type": 0}, ...]}, ...]}
// Results (MapTR's _format_bbox):
//   {"meta": {...}, "results": [{"sample_token": T, "vectors": [{"pts", "pts_num",
//             "cls_name", "type", "confidence_level": s}, ...]}, ...]}
// `results` may also be an object keyed by sample token. The class of a
// vector is its integer "type" (as MapTR reads it), else its "cls_name".
// Our own results files add "config_hash", "dataset_cache_hash" and
// "checkpoint" to meta. Coordinates: metres, model (LiDAR/ego) frame.
//
// For C-mAP (eval/consistency/cmap.h) a sample may also carry its scene and
// the pose of its coordinate frame, and a prediction its track identity:
//   {"sample_token": T, "scene_token": S,
//    "model2global": {"rotation": [[r00, r01, r02], [..], [..]],
//                     "translation": [x, y, z]},
//    "vectors": [{..., "track_id": 12}, ...]}
// Both keys are optional (MapTR's files have neither, and still score mAP);
// they are all-or-none per file.
//
//   auto gt = dtcl::eval::read_gt_file("gt.json", classes);
//   auto res = dtcl::eval::read_results_file("results.json", classes);
//   auto samples = dtcl::eval::pair_by_token(std::move(gt), std::move(res));
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/geometry/polyline.h"
#include "eval/chamfer_ap.h"
#include "eval/frame_sequence.h"

namespace dtcl::eval {

/// The scene / pose side of a file: one SequenceFrame per token, or none
/// (then `missing`, when read from a file, says which sample lacks which key).
struct SequenceInfo {
  std::vector<SequenceFrame> frames;
  std::string missing;
  bool present() const { return !frames.empty(); }
};

struct GtFile {
  std::vector<std::string> tokens;
  std::vector<std::vector<MapInstance>> vectors;  ///< per token
  SequenceInfo sequence;
};

struct ResultsFile {
  nlohmann::json meta = nlohmann::json::object();
  std::vector<std::string> tokens;
  std::vector<std::vector<ScoredInstance>> vectors;  ///< per token
  SequenceInfo sequence;
  /// Per token, one track identity per vector; empty when the file has
  /// none ("track_id" is all-or-none per file).
  std::vector<std::vector<int64_t>> track_ids;
};

/// Reads a GT file. Vectors whose class is not among `class_names` get
/// label -1 (the evaluator ignores them). Throws dtcl::Error(kIo/kData, path).
GtFile read_gt_file(const std::string& path, const std::vector<std::string>& class_names);

/// Reads a results file (list or token-keyed object form).
ResultsFile read_results_file(const std::string& path, const std::vector<std::string>& class_names);

/// Writes files MapTR's evaluator reads (atomically). Labels outside
/// `class_names` throw dtcl::Error(kData).
void write_gt_file(const std::string& path, const GtFile& gt,
                   const std::vector<std::string>& class_names);
void write_results_file(const std::string& path, const ResultsFile& results,
                        const std::vector<std::string>& class_names);

/// The meta block of our results files: MapTR's modality flags plus the
/// provenance keys.
nlohmann::json make_results_meta(const std::string& config_hash,
                                 const std::string& dataset_cache_hash,
                                 const std::string& checkpoint);

/// Pairs results with GT by sample token, in GT order. Throws
/// dtcl::Error(kData, "results") with the counts of GT tokens missing from
/// the results and of result tokens not in the GT when they differ, and for
/// duplicate tokens.
std::vector<EvalSample> pair_by_token(GtFile gt, ResultsFile results);

/// The metrics JSON: {"AP": {class: {threshold: ap}}, "AP_mean": {class: ap},
/// "mAP": m, "num_gts": {...}, "num_preds": {...}, "thresholds": [...],
/// "num_samples": n, "seconds": s, "protocol": {...}}.
nlohmann::json metrics_to_json(const EvalResult& r, const EvalOptions& options);

}  // namespace dtcl::eval
