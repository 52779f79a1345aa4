// C-mAP's input from files: GT and results paired by token with each
// sample's scene and pose, and the coordinates laid out on MapTracker's
// canvas axes.
//
// MapTracker rasterises in its ego frame (x forward over 60 m = 200 px,
// y left over 30 m = 100 px: 0.3 m pixels). Our nuScenes model frame is
// MapTR's LiDAR frame (x right over 30 m, y forward over 60 m); its samples
// are turned by 90 degrees (x' = y, y' = -x, poses right-multiplied by the
// same turn: exact in floating point) so the canvas, the pixel truncation
// and the warps are MapTracker's own on the same map.
//
//   auto samples = pair_for_cmap(std::move(gt), std::move(res), "gt.json", "res.json");
//   CmapOptions opt;
//   opt.grid = cmap_layout({-15, -30, 15, 30}, samples);  // turns them
//   CmapResult r = evaluate_cmap(samples, opt);
#pragma once

#include <array>
#include <string>
#include <vector>

#include "eval/consistency/cmap.h"
#include "eval/map_json.h"

namespace dtcl::eval {

/// MapTracker's canvas resolution: canvas_size 200 px over roi_size 60 m.
constexpr double kCmapPixelsPerMetre = 200.0 / 60.0;

/// Pairs results with GT by token (in GT order, as pair_by_token) and
/// attaches each sample's scene and pose, from the GT file or else from the
/// results file, and the results' track identities. Throws
/// dtcl::Error(kData, gt_path) naming the missing key when neither file has
/// them, and dtcl::Error(kData, results_path) when the results' scene or
/// pose of a token differs from the GT's.
std::vector<CmapSample> pair_for_cmap(GtFile gt, ResultsFile results, const std::string& gt_path,
                                      const std::string& results_path);

/// The canvas for coordinates in `range` ([xmin, ymin, xmax, ymax],
/// metres). A range longer along y than along x is taken as x right /
/// y forward and `samples` are turned to x forward / y left (see above);
/// the canvas is the turned range at kCmapPixelsPerMetre.
RasterGrid cmap_layout(const std::array<double, 4>& range, std::vector<CmapSample>& samples);

/// {"C-AP": {class: {threshold: ap}}, "C-AP_mean": {class: ap}, "C-mAP": m,
///  "num_gts", "num_preds", "num_gt_tracks", "num_pred_tracks",
///  "inconsistent": {class: {threshold: n}}, "identities": "given" | "built",
///  "protocol": {...}} — the "consistency" block of the metrics JSON.
nlohmann::json cmap_to_json(const CmapResult& r, const CmapOptions& options);

/// One line per class: AP (mAP protocol) beside C-AP, then mAP beside C-mAP.
/// The two results must list the same classes.
std::string format_map_beside_cmap(const EvalResult& map, const CmapResult& cmap);

}  // namespace dtcl::eval
