#include "eval/consistency/cmap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "core/error.h"
#include "core/parallel_for.h"
#include "core/stopwatch.h"
#include "core/str_format.h"
#include "eval/chamfer.h"
#include "eval/chamfer_ap.h"
#include "eval/consistency/line_simplify.h"
#include "eval/consistency/track_ids.h"
#include "eval/resample.h"

namespace dtcl::eval {
namespace {

// A pair is skipped when a lower bound of its distance exceeds the largest
// threshold by more than this (guards the bound's own rounding).
constexpr double kBoundSlack = 1e-9;

bool finite_line(const Polyline& line) {
  for (const Point2& p : line) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  }
  return true;
}

// One frame, per class: GT lines for tracking and for the Chamfer matching,
// and the predictions that take part (their index in the sample).
struct FrameData {
  std::vector<std::vector<Polyline>> gt_track;
  std::vector<std::vector<PointSet>> gt_eval;
  std::vector<std::vector<int>> pred_index;
  std::vector<std::vector<Polyline>> pred_track;
};

// Per class and threshold, the evaluated predictions of a scene in
// MapTracker's order: (score, TP).
struct Scored {
  double score;
  bool tp;
};
struct SceneResult {
  std::vector<std::vector<std::vector<Scored>>> per_ct;  // [c][t]
  std::vector<std::vector<int64_t>> inconsistent;        // [c][t]
  std::vector<int64_t> num_gts, num_preds, num_gt_tracks, num_pred_tracks;
};

FrameData prepare_frame(const CmapSample& s, const CmapOptions& opt, bool given_ids,
                        const LineSimplifier& simplifier) {
  const size_t nc = opt.class_names.size();
  FrameData f;
  f.gt_track.resize(nc);
  f.gt_eval.resize(nc);
  f.pred_index.resize(nc);
  f.pred_track.resize(nc);
  for (const MapInstance& g : s.gts) {
    if (g.label < 0 || g.label >= static_cast<int>(nc)) continue;
    DTCL_CHECK(g.points.size() >= 2, ErrorKind::kData, s.token, "a GT instance of class ",
               opt.class_names[static_cast<size_t>(g.label)], " has ", g.points.size(),
               " point(s); GT lines need at least 2");
    DTCL_CHECK(finite_line(g.points), ErrorKind::kData, s.token,
               "a GT instance has a non-finite coordinate");
    const auto c = static_cast<size_t>(g.label);
    f.gt_track[c].push_back(resample_linear(g.points, opt.num_track_points));
    const Polyline simple = opt.gt_simplify_tolerance > 0
                                ? simplifier.simplify(g.points, opt.gt_simplify_tolerance)
                                : g.points;
    f.gt_eval[c].emplace_back(
        resample_linear(resample_linear(simple, opt.num_track_points), opt.num_eval_points));
  }
  for (size_t k = 0; k < s.preds.size(); ++k) {
    const ScoredInstance& p = s.preds[k];
    if (p.label < 0 || p.label >= static_cast<int>(nc)) continue;
    if (p.points.size() < 2) continue;  // not a detection (MapTracker's format_results drops it)
    DTCL_CHECK(finite_line(p.points) && std::isfinite(p.score), ErrorKind::kData, s.token,
               "a prediction has a non-finite coordinate or score");
    if (!given_ids && !(p.score > opt.score_threshold)) continue;
    const auto c = static_cast<size_t>(p.label);
    f.pred_index[c].push_back(static_cast<int>(k));
    f.pred_track[c].push_back(resample_linear(p.points, opt.num_track_points));
  }
  return f;
}

// For each prediction, the GT with the smallest Chamfer distance (lowest
// index on ties) if that distance is <= t_max, else -1.
void best_gts(const std::vector<PointSet>& p, const std::vector<PointSet>& g, double t_max,
              std::vector<double>& best_cd, std::vector<int>& best_gt) {
  best_cd.assign(p.size(), std::numeric_limits<double>::infinity());
  best_gt.assign(p.size(), -1);
  for (size_t k = 0; k < p.size(); ++k) {
    for (size_t j = 0; j < g.size(); ++j) {
      if (bbox_distance(p[k], g[j]) > t_max + kBoundSlack) continue;
      if (chamfer_lower_bound(p[k], g[j]) > t_max + kBoundSlack) continue;
      const double cd = chamfer_distance_within(p[k], g[j], std::min(t_max, best_cd[k]));
      if (cd <= t_max && cd < best_cd[k]) {
        best_cd[k] = cd;
        best_gt[k] = static_cast<int>(j);
      }
    }
  }
}

SceneResult evaluate_scene(const std::vector<CmapSample>& samples, const std::vector<size_t>& idx,
                           const CmapOptions& opt, bool given_ids,
                           const LineSimplifier& simplifier) {
  const size_t nc = opt.class_names.size(), nt = opt.thresholds.size();
  const double t_max = *std::max_element(opt.thresholds.begin(), opt.thresholds.end());
  SceneResult r;
  r.per_ct.assign(nc, std::vector<std::vector<Scored>>(nt));
  r.inconsistent.assign(nc, std::vector<int64_t>(nt, 0));
  r.num_gts.assign(nc, 0);
  r.num_preds.assign(nc, 0);

  std::vector<FrameData> frames;
  std::vector<FramePose> poses;
  std::vector<ClassLines> gt_lines, pred_lines;
  for (size_t i : idx) {
    frames.push_back(prepare_frame(samples[i], opt, given_ids, simplifier));
    poses.push_back(samples[i].frame.pose);
    gt_lines.push_back(frames.back().gt_track);
    pred_lines.push_back(frames.back().pred_track);
  }
  TrackOptions topt;
  topt.grid = opt.grid;
  topt.polygon.assign(nc, false);
  for (size_t c = 0; c < nc; ++c) {
    topt.polygon[c] = std::find(opt.polygon_classes.begin(), opt.polygon_classes.end(),
                                opt.class_names[c]) != opt.polygon_classes.end();
  }
  topt.gt_iou_thresh = opt.gt_iou_thresh;
  topt.pred_iou_thresh = opt.pred_iou_thresh;
  topt.cons_frames = opt.cons_frames;
  const SceneTracks gt_tracks = gt_track_ids(gt_lines, poses, topt);
  r.num_gt_tracks = gt_tracks.num_tracks;
  // pred_order[f][c]: (index into pred_index[c], identity) in MapTracker's order.
  std::vector<std::vector<std::vector<std::pair<int, int64_t>>>> pred_order(frames.size());
  r.num_pred_tracks.assign(nc, 0);
  if (given_ids) {
    std::vector<std::unordered_map<int64_t, int>> seen(nc);
    for (size_t f = 0; f < frames.size(); ++f) {
      pred_order[f].resize(nc);
      const CmapSample& s = samples[idx[f]];
      for (size_t c = 0; c < nc; ++c) {
        for (size_t k = 0; k < frames[f].pred_index[c].size(); ++k) {
          const int64_t id = s.pred_track_ids[static_cast<size_t>(frames[f].pred_index[c][k])];
          pred_order[f][c].emplace_back(static_cast<int>(k), id);
          seen[c].emplace(id, 0);
        }
      }
    }
    for (size_t c = 0; c < nc; ++c) r.num_pred_tracks[c] = static_cast<int64_t>(seen[c].size());
  } else {
    const SceneTracks pt = pred_track_ids(pred_lines, poses, topt);
    r.num_pred_tracks = pt.num_tracks;
    for (size_t f = 0; f < frames.size(); ++f) {
      pred_order[f].resize(nc);
      for (size_t c = 0; c < nc; ++c) {
        for (int k : pt.order[f][c]) {
          pred_order[f][c].emplace_back(k, pt.ids[f][c][static_cast<size_t>(k)]);
        }
      }
    }
  }

  // owner[c][t]: GT identity (or -1, unmatched) → the predicted track that
  // matched it first.
  std::vector<std::vector<std::unordered_map<int64_t, int64_t>>> owner(
      nc, std::vector<std::unordered_map<int64_t, int64_t>>(nt));
  std::vector<double> best_cd;
  std::vector<int> best_gt;
  for (size_t f = 0; f < frames.size(); ++f) {
    const CmapSample& s = samples[idx[f]];
    for (size_t c = 0; c < nc; ++c) {
      const std::vector<PointSet>& g = frames[f].gt_eval[c];
      const auto& order = pred_order[f][c];
      r.num_gts[c] += static_cast<int64_t>(g.size());
      r.num_preds[c] += static_cast<int64_t>(order.size());
      if (order.empty() || g.empty()) continue;  // _evaluate_single returns nothing
      std::vector<PointSet> p;
      std::vector<double> scores;
      p.reserve(order.size());
      for (const auto& o : order) {
        const ScoredInstance& pr =
            s.preds[static_cast<size_t>(frames[f].pred_index[c][static_cast<size_t>(o.first)])];
        p.emplace_back(resample_linear(pr.points, opt.num_eval_points));
        scores.push_back(pr.score);
      }
      best_gts(p, g, t_max, best_cd, best_gt);
      std::vector<int> by_score(p.size());
      std::iota(by_score.begin(), by_score.end(), 0);
      std::stable_sort(by_score.begin(), by_score.end(), [&](int a, int b) {
        return scores[static_cast<size_t>(a)] > scores[static_cast<size_t>(b)];
      });
      for (size_t t = 0; t < nt; ++t) {
        const double thr = opt.thresholds[t];
        std::vector<int> matched(p.size(), -1);  // GT index of each TP
        std::vector<char> taken(g.size(), 0);
        for (int k : by_score) {
          const auto ku = static_cast<size_t>(k);
          if (best_gt[ku] >= 0 && best_cd[ku] <= thr && !taken[static_cast<size_t>(best_gt[ku])]) {
            taken[static_cast<size_t>(best_gt[ku])] = 1;
            matched[ku] = best_gt[ku];
          }
        }
        // pred2gt_global_matching: a dict keyed by predicted identity (a
        // later prediction with the same identity overwrites).
        std::unordered_map<int64_t, int64_t> pred2gt;
        for (size_t k = 0; k < p.size(); ++k) {
          pred2gt[order[k].second] =
              matched[k] >= 0 ? gt_tracks.ids[f][c][static_cast<size_t>(matched[k])] : -1;
        }
        for (size_t k = 0; k < p.size(); ++k) {
          bool tp = matched[k] >= 0;
          if (opt.consistency) {
            const int64_t pid = order[k].second;
            const int64_t gid = pred2gt[pid];
            auto it = owner[c][t].find(gid);
            if (it == owner[c][t].end()) {
              owner[c][t].emplace(gid, pid);
            } else if (it->second != pid) {
              if (tp) ++r.inconsistent[c][t];
              tp = false;
            }
          }
          r.per_ct[c][t].push_back({scores[k], tp});
        }
      }
    }
  }
  return r;
}

}  // namespace

void CmapOptions::validate() const {
  DTCL_CHECK(!class_names.empty(), ErrorKind::kConfig, "cmap.classes", "needs at least one class");
  DTCL_CHECK(!thresholds.empty(), ErrorKind::kConfig, "cmap.thresholds",
             "needs at least one threshold");
  for (double t : thresholds) {
    DTCL_CHECK(t > 0, ErrorKind::kConfig, "cmap.thresholds", "thresholds must be > 0 metres, got ",
               t);
  }
  DTCL_CHECK(num_eval_points >= 2, ErrorKind::kConfig, "cmap.num_eval_points", "must be >= 2, got ",
             num_eval_points);
  DTCL_CHECK(num_track_points >= 2, ErrorKind::kConfig, "cmap.num_track_points",
             "must be >= 2, got ", num_track_points);
  DTCL_CHECK(gt_simplify_tolerance >= 0, ErrorKind::kConfig, "cmap.gt_simplify_tolerance",
             "must be >= 0, got ", gt_simplify_tolerance);
  DTCL_CHECK(cons_frames >= 1, ErrorKind::kConfig, "cmap.cons_frames", "must be >= 1, got ",
             cons_frames);
  DTCL_CHECK(grid.width > 0 && grid.height > 0 && grid.size_x > 0 && grid.size_y > 0,
             ErrorKind::kConfig, "cmap.grid", "needs a positive canvas and range, got ", grid.width,
             " x ", grid.height, " px over ", grid.size_x, " x ", grid.size_y, " m");
  DTCL_CHECK(grid.thickness >= 1, ErrorKind::kConfig, "cmap.grid.thickness", "must be >= 1, got ",
             grid.thickness);
  DTCL_CHECK(num_threads >= 0, ErrorKind::kConfig, "cmap.num_threads", "must be >= 0, got ",
             num_threads);
}

CmapResult evaluate_cmap(const std::vector<CmapSample>& samples, const CmapOptions& options) {
  options.validate();
  const Stopwatch since_start;
  const size_t nc = options.class_names.size(), nt = options.thresholds.size();

  size_t with_ids = 0;
  for (const CmapSample& s : samples) {
    if (!s.pred_track_ids.empty()) {
      ++with_ids;
      DTCL_CHECK(s.pred_track_ids.size() == s.preds.size(), ErrorKind::kData, s.token, "has ",
                 s.pred_track_ids.size(), " track identities for ", s.preds.size(),
                 " predictions; expected one per prediction");
    }
  }
  // A sample without predictions carries no identities either way.
  size_t with_preds = 0;
  for (const CmapSample& s : samples) with_preds += s.preds.empty() ? 0 : 1;
  const bool given_ids = with_ids > 0;
  DTCL_CHECK(!given_ids || with_ids == with_preds, ErrorKind::kData, "results",
             "track identities are given for ", with_ids, " of the ", with_preds,
             " samples with predictions; give them for all or none");

  std::vector<SequenceFrame> frames;
  frames.reserve(samples.size());
  for (const CmapSample& s : samples) frames.push_back(s.frame);
  const std::vector<std::vector<size_t>> scenes = group_by_scene(frames);

  std::vector<SceneResult> per_scene(scenes.size());
  const int threads = static_cast<int>(std::max<size_t>(
      1, std::min(static_cast<size_t>(worker_threads(options.num_threads)), scenes.size())));
  parallel_for_with_state(
      scenes.size(), threads, [] { return LineSimplifier(); },
      [&](LineSimplifier& simp, size_t i) {
        per_scene[i] = evaluate_scene(samples, scenes[i], options, given_ids, simp);
      });

  CmapResult r;
  r.reset(options.class_names, options.thresholds);
  r.num_samples = static_cast<int64_t>(samples.size());
  r.num_scenes = static_cast<int64_t>(scenes.size());
  r.given_identities = given_ids;
  r.num_threads = threads;
  r.num_gt_tracks.assign(nc, 0);
  r.num_pred_tracks.assign(nc, 0);
  r.inconsistent.assign(nc, std::vector<int64_t>(nt, 0));
  for (const SceneResult& s : per_scene) {
    for (size_t c = 0; c < nc; ++c) {
      r.num_gts[c] += s.num_gts[c];
      r.num_preds[c] += s.num_preds[c];
      r.num_gt_tracks[c] += s.num_gt_tracks[c];
      r.num_pred_tracks[c] += s.num_pred_tracks[c];
      for (size_t t = 0; t < nt; ++t) r.inconsistent[c][t] += s.inconsistent[c][t];
    }
  }
  // get_mAP: eps = np.finfo(np.float32).eps, sums in float64.
  double total = 0.0;
  for (size_t t = 0; t < nt; ++t) {
    for (size_t c = 0; c < nc; ++c) {
      std::vector<Scored> all;
      for (const SceneResult& s : per_scene) {
        all.insert(all.end(), s.per_ct[c][t].begin(), s.per_ct[c][t].end());
      }
      std::stable_sort(all.begin(), all.end(),
                       [](const Scored& a, const Scored& b) { return a.score > b.score; });
      r.ap[c][t] = ranked_average_precision<double>(all.size(), r.num_gts[c],
                                                    [&](size_t k) { return all[k].tp; });
      r.ap_mean[c] += r.ap[c][t];
      total += r.ap[c][t];
    }
  }
  for (size_t c = 0; c < nc; ++c) r.ap_mean[c] /= static_cast<double>(nt);
  r.cmap = total / static_cast<double>(nc * nt);
  r.seconds = since_start.seconds();
  return r;
}

std::string format_cmap_table(const CmapResult& r) {
  return format_ap_rows(
             r, "CAP@", "C-AP",
             {{"GT", &r.num_gts}, {"pred", &r.num_preds}, {"tracks", &r.num_pred_tracks}}) +
         str_format("C-mAP %.4f  (%lld samples, %lld scenes, %s, %d threads, %.2f s)\n", r.cmap,
                    static_cast<long long>(r.num_samples), static_cast<long long>(r.num_scenes),
                    r.given_identities ? "identities given" : "tracks built (score > thr)",
                    r.num_threads, r.seconds);
}

}  // namespace dtcl::eval
