// Consistency-aware mean average precision (C-mAP), exactly as MapTracker
// computes it (woodfrog/maptracker, tools/tracking/prepare_gt_tracks.py,
// prepare_pred_tracks.py, calculate_cmap.py, cmap_utils/*; docs/eval.md
// has the full list of what is matched and every constant's source).
//
// Per scene (scenes by name, frames in input order):
// 1. GT tracks: consecutive GT frames matched by mask IoU after warping by
//    the poses (eval/consistency/track_ids.h).
// 2. Prediction tracks: a model's own identities when it gives them; else
//    the predictions above the score threshold (0.4) linked over the last
//    5 frames the same way.
// 3. Per frame and class, Chamfer matching as MapTracker's instance_match
//    (200 points, best GT fixed up front, by descending score, one GT
//    once, CD <= t), for t in 0.5 / 1.0 / 1.5 m. A frame without GT or
//    without predictions of a class contributes no prediction of it.
// 4. Consistency: the first predicted track that matches a GT track owns
//    it for the rest of the scene; a TP of another predicted track on an
//    owned GT track is an FP.
// AP per class and threshold is VOC "area" AP in float64; C-mAP per class
// is its mean over the thresholds, C-mAP the mean over classes and
// thresholds. Score ties keep input order (scene, frame, the order
// MapTracker lists the frame's predictions in).
//
//   CmapOptions opt;                        // MapTracker nuScenes defaults
//   CmapResult r = evaluate_cmap(samples, opt);
//   std::cout << format_cmap_table(r);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/polyline.h"
#include "eval/average_precision.h"
#include "eval/consistency/instance_raster.h"
#include "eval/frame_sequence.h"

namespace dtcl::eval {

struct CmapOptions {
  /// Class names by label index.
  std::vector<std::string> class_names{"divider", "ped_crossing", "boundary"};
  /// Classes rasterised as filled polygons (MapTracker: label 0, ped_crossing).
  std::vector<std::string> polygon_classes{"ped_crossing"};
  /// calculate_cmap.py: thresholds_list = [0.5, 1.0, 1.5] (metres, inclusive).
  std::vector<double> thresholds{0.5, 1.0, 1.5};
  /// calculate_cmap.py: INTERP_NUM = 200 points per line for the Chamfer distance.
  int num_eval_points = 200;
  /// Points of the lines that are rasterised for tracking, and the GT's
  /// first resampling (VectorizeMap sample_num = num_points = 20;
  /// filter_vectors num_interp = 20; get_gts interp_fixed_num(vec, 20)).
  int num_track_points = 20;
  /// The evaluation GT is simplified first (VectorizeMap simplify=True:
  /// shapely simplify(0.2, preserve_topology=True)); 0 = off.
  double gt_simplify_tolerance = 0.2;
  /// prepare_pred_tracks.py --thr 0.4: predictions kept (score > thr) when
  /// the tracks are built here.
  double score_threshold = 0.4;
  /// prepare_pred_tracks.py --cons_frames 5.
  int cons_frames = 5;
  /// prepare_gt_tracks.py thresh=0.01; prepare_pred_tracks.py thresh=0.001.
  double gt_iou_thresh = 0.01;
  double pred_iou_thresh = 0.001;
  /// The matching canvas (configs: roi_size, pc_range, canvas_size, thickness).
  RasterGrid grid;
  /// calculate_cmap.py --consist 1; false gives MapTracker's plain AP on the
  /// same predictions.
  bool consistency = true;
  /// Worker threads (scenes run in parallel); 0 = all cores.
  int num_threads = 0;

  /// Throws dtcl::Error(kConfig) naming the bad field.
  void validate() const;
};

/// One sample. `pred_track_ids` is empty for a model without identities
/// (tracks are built), else one identity per prediction (then no score
/// threshold is applied, as calculate_cmap.py reads a tracker's output).
struct CmapSample {
  std::string token;
  SequenceFrame frame;
  std::vector<MapInstance> gts;
  std::vector<ScoredInstance> preds;
  std::vector<int64_t> pred_track_ids;
};

/// The ApTable's ap[c][t] are consistency-aware APs, ap_mean MapTracker's
/// "Category mean AP"; num_gts counts all frames' GTs, num_preds the
/// predictions in tracks.
struct CmapResult : ApTable {
  /// Mean over classes and thresholds (MapTracker's "mean AP").
  double cmap = 0.0;
  std::vector<int64_t> num_gt_tracks;    ///< per class
  std::vector<int64_t> num_pred_tracks;  ///< per class
  /// inconsistent[c][t]: Chamfer TPs turned FP by the consistency rule.
  std::vector<std::vector<int64_t>> inconsistent;
  int64_t num_samples = 0;
  int64_t num_scenes = 0;
  bool given_identities = false;  ///< the predictions carried identities
  int num_threads = 1;
  double seconds = 0.0;
};

/// Evaluates `samples`. Throws dtcl::Error(kData, token) for a GT of < 2
/// points, non-finite values, or identities given for some samples only or
/// not one per prediction.
CmapResult evaluate_cmap(const std::vector<CmapSample>& samples, const CmapOptions& options);

/// AP per class x threshold, C-mAP per class, C-mAP, counts.
std::string format_cmap_table(const CmapResult& r);

}  // namespace dtcl::eval
