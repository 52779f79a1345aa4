#include "eval/consistency/cmap_input.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <unordered_map>

#include "core/error.h"

namespace dtcl::eval {
namespace {

bool same_frame(const SequenceFrame& a, const SequenceFrame& b) {
  return a.scene == b.scene && a.pose.rotation == b.pose.rotation &&
         a.pose.translation == b.pose.translation;
}

}  // namespace

std::vector<CmapSample> pair_for_cmap(GtFile gt, ResultsFile results, const std::string& gt_path,
                                      const std::string& results_path) {
  const bool gt_has = gt.sequence.present();
  const bool res_has = results.sequence.present();
  if (!gt_has && !res_has) {
    DTCL_FAIL(ErrorKind::kData, gt_path,
              "C-mAP needs every sample's \"scene_token\" and \"model2global\" (scene order and "
              "pose) in the GT or the results file; ",
              gt.sequence.missing.empty() ? std::string("it has none") : gt.sequence.missing,
              " (and neither has ", results_path,
              "); write them with this version's `dtcl gt` / `dtcl infer`");
  }
  std::vector<SequenceFrame> res_frames = std::move(results.sequence.frames);
  std::vector<std::vector<int64_t>> ids = std::move(results.track_ids);
  const std::vector<std::string> res_tokens = results.tokens;
  std::vector<SequenceFrame> gt_frames = std::move(gt.sequence.frames);
  const std::vector<std::string> gt_tokens = gt.tokens;
  std::vector<EvalSample> paired = pair_by_token(std::move(gt), std::move(results));

  std::unordered_map<std::string, size_t> res_index;
  for (size_t i = 0; i < res_tokens.size(); ++i) res_index.emplace(res_tokens[i], i);
  std::vector<CmapSample> out(paired.size());
  for (size_t s = 0; s < paired.size(); ++s) {
    CmapSample& c = out[s];
    c.token = std::move(paired[s].token);
    c.gts = std::move(paired[s].gts);
    c.preds = std::move(paired[s].preds);
    const size_t r = res_index.at(c.token);
    if (gt_has) {
      c.frame = gt_frames[s];
      DTCL_CHECK(!res_has || same_frame(c.frame, res_frames[r]), ErrorKind::kData, results_path,
                 "sample ", c.token, ": the scene or pose differs from the GT file's (", gt_path,
                 ")");
    } else {
      c.frame = res_frames[r];
    }
    if (!ids.empty()) c.pred_track_ids = std::move(ids[r]);
    // A sample without predictions carries no identities either way.
    if (c.preds.empty()) c.pred_track_ids.clear();
  }
  return out;
}

RasterGrid cmap_layout(const std::array<double, 4>& range, std::vector<CmapSample>& samples) {
  const double xmin = range[0], ymin = range[1], xmax = range[2], ymax = range[3];
  DTCL_CHECK(xmax > xmin && ymax > ymin, ErrorKind::kUsage, "range",
             "expected xmin < xmax and ymin < ymax, got [", xmin, ", ", ymin, ", ", xmax, ", ",
             ymax, "]");
  RasterGrid g;
  const bool turn = (ymax - ymin) > (xmax - xmin);
  if (turn) {
    // x' = y, y' = -x; p = A p' with A = [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
    // so frame'→global = (frame→global) · A.
    for (CmapSample& s : samples) {
      for (MapInstance& m : s.gts)
        for (Point2& p : m.points) p = {p.y, -p.x};
      for (ScoredInstance& m : s.preds)
        for (Point2& p : m.points) p = {p.y, -p.x};
      std::array<double, 9>& r = s.frame.pose.rotation;
      for (size_t i = 0; i < 3; ++i) {
        const double c0 = r[3 * i], c1 = r[3 * i + 1];
        r[3 * i] = c1;
        r[3 * i + 1] = -c0;
      }
    }
    g.origin_x = ymin;
    g.origin_y = -xmax;
    g.size_x = ymax - ymin;
    g.size_y = xmax - xmin;
  } else {
    g.origin_x = xmin;
    g.origin_y = ymin;
    g.size_x = xmax - xmin;
    g.size_y = ymax - ymin;
  }
  g.width = static_cast<int>(std::lround(g.size_x * kCmapPixelsPerMetre));
  g.height = static_cast<int>(std::lround(g.size_y * kCmapPixelsPerMetre));
  return g;
}

nlohmann::json cmap_to_json(const CmapResult& r, const CmapOptions& options) {
  nlohmann::json ap = nlohmann::json::object(), ap_mean = nlohmann::json::object(),
                 num_gts = nlohmann::json::object(), num_preds = nlohmann::json::object(),
                 gt_tracks = nlohmann::json::object(), pred_tracks = nlohmann::json::object(),
                 inconsistent = nlohmann::json::object();
  for (size_t c = 0; c < r.class_names.size(); ++c) {
    nlohmann::json per_t = nlohmann::json::object(), inc = nlohmann::json::object();
    for (size_t t = 0; t < r.thresholds.size(); ++t) {
      per_t[threshold_key(r.thresholds[t])] = r.ap[c][t];
      inc[threshold_key(r.thresholds[t])] = r.inconsistent[c][t];
    }
    const std::string& n = r.class_names[c];
    ap[n] = per_t;
    inconsistent[n] = inc;
    ap_mean[n] = r.ap_mean[c];
    num_gts[n] = r.num_gts[c];
    num_preds[n] = r.num_preds[c];
    gt_tracks[n] = r.num_gt_tracks[c];
    pred_tracks[n] = r.num_pred_tracks[c];
  }
  return {{"C-AP", ap},
          {"C-AP_mean", ap_mean},
          {"C-mAP", r.cmap},
          {"num_gts", num_gts},
          {"num_preds", num_preds},
          {"num_gt_tracks", gt_tracks},
          {"num_pred_tracks", pred_tracks},
          {"inconsistent", inconsistent},
          {"identities", r.given_identities ? "given" : "built"},
          {"num_scenes", r.num_scenes},
          {"seconds", r.seconds},
          {"protocol",
           {{"source",
             "MapTracker tools/tracking (prepare_gt_tracks, prepare_pred_tracks, calculate_cmap)"},
            {"thresholds", options.thresholds},
            {"num_eval_points", options.num_eval_points},
            {"num_track_points", options.num_track_points},
            {"gt_simplify_tolerance", options.gt_simplify_tolerance},
            {"score_threshold", r.given_identities ? nlohmann::json(nullptr)
                                                   : nlohmann::json(options.score_threshold)},
            {"cons_frames", options.cons_frames},
            {"gt_iou_thresh", options.gt_iou_thresh},
            {"pred_iou_thresh", options.pred_iou_thresh},
            {"canvas", {options.grid.width, options.grid.height}},
            {"thickness", options.grid.thickness},
            {"consistency", options.consistency}}}};
}

std::string format_map_beside_cmap(const EvalResult& map, const CmapResult& cmap) {
  DTCL_CHECK(map.class_names == cmap.class_names, ErrorKind::kRuntime, "format_map_beside_cmap",
             "the two results list different classes");
  std::ostringstream os;
  char buf[256];
  const char* mean_label = "mean (mAP / C-mAP)";
  size_t w = std::strlen(mean_label);
  for (const std::string& n : map.class_names) w = std::max(w, n.size());
  std::snprintf(buf, sizeof(buf), "%-*s %9s %9s\n", static_cast<int>(w), "class", "AP", "C-AP");
  os << buf;
  for (size_t c = 0; c < map.class_names.size(); ++c) {
    std::snprintf(buf, sizeof(buf), "%-*s %9.4f %9.4f\n", static_cast<int>(w),
                  map.class_names[c].c_str(), map.ap_mean[c], cmap.ap_mean[c]);
    os << buf;
  }
  std::snprintf(buf, sizeof(buf), "%-*s %9.4f %9.4f\n", static_cast<int>(w), mean_label, map.map,
                cmap.cmap);
  os << buf;
  return os.str();
}

}  // namespace dtcl::eval
