#include "eval/consistency/track_ids.h"

#include <algorithm>
#include <unordered_set>

#include "core/error.h"
#include "eval/consistency/frame_masks.h"

namespace dtcl::eval {
namespace {

SceneTracks empty_tracks(const std::vector<ClassLines>& frames, size_t num_classes) {
  SceneTracks t;
  t.ids.resize(frames.size());
  t.order.resize(frames.size());
  t.num_tracks.assign(num_classes, 0);
  for (size_t f = 0; f < frames.size(); ++f) {
    t.ids[f].resize(num_classes);
    t.order[f].resize(num_classes);
  }
  return t;
}

void check_inputs(const std::vector<ClassLines>& frames, const std::vector<FramePose>& poses,
                  const TrackOptions& opt) {
  DTCL_CHECK(frames.size() == poses.size(), ErrorKind::kRuntime, "track_ids",
             "frames and poses differ in count: ", frames.size(), " vs ", poses.size());
  for (const ClassLines& f : frames) {
    DTCL_CHECK(f.size() == opt.polygon.size(), ErrorKind::kRuntime, "track_ids", "a frame has ",
               f.size(), " classes, the options ", opt.polygon.size());
  }
}

// The first frame: identities 0.. in index order.
void first_frame(SceneTracks& t, const ClassLines& f0) {
  for (size_t c = 0; c < f0.size(); ++c) {
    for (size_t k = 0; k < f0[c].size(); ++k) {
      t.ids[0][c].push_back(t.num_tracks[c]++);
      t.order[0][c].push_back(static_cast<int>(k));
    }
  }
}

}  // namespace

SceneTracks gt_track_ids(const std::vector<ClassLines>& frames, const std::vector<FramePose>& poses,
                         const TrackOptions& opt) {
  check_inputs(frames, poses, opt);
  const size_t nc = opt.polygon.size();
  SceneTracks t = empty_tracks(frames, nc);
  if (frames.empty()) return t;
  first_frame(t, frames[0]);
  NormalizedFrame prev = normalize_frame(frames[0], opt.grid, opt.gt_normalize_eps);
  for (size_t f = 1; f < frames.size(); ++f) {
    NormalizedFrame cur = normalize_frame(frames[f], opt.grid, opt.gt_normalize_eps);
    const std::vector<ClassMatch> m =
        match_masks(warped_masks(prev, prev2curr(poses[f - 1], poses[f]), opt.grid, opt.polygon),
                    current_masks(cur, opt.grid, opt.polygon), opt.gt_iou_thresh);
    for (size_t c = 0; c < nc; ++c) {
      for (size_t k = 0; k < frames[f][c].size(); ++k) {
        const int src = m[c].tgt_to_src[k];
        t.ids[f][c].push_back(src >= 0 ? t.ids[f - 1][c][static_cast<size_t>(src)]
                                       : t.num_tracks[c]++);
        t.order[f][c].push_back(static_cast<int>(k));
      }
    }
    prev = std::move(cur);
  }
  return t;
}

SceneTracks pred_track_ids(const std::vector<ClassLines>& frames,
                           const std::vector<FramePose>& poses, const TrackOptions& opt) {
  check_inputs(frames, poses, opt);
  const size_t nc = opt.polygon.size();
  SceneTracks t = empty_tracks(frames, nc);
  if (frames.empty()) return t;
  std::vector<NormalizedFrame> norm;
  norm.reserve(frames.size());
  for (const ClassLines& f : frames) norm.push_back(normalize_frame(f, opt.grid, 0.0));
  first_frame(t, frames[0]);
  for (size_t f = 1; f < frames.size(); ++f) {
    const ClassMasks cur = current_masks(norm[f], opt.grid, opt.polygon);
    const size_t first =
        f > static_cast<size_t>(opt.cons_frames) ? f - static_cast<size_t>(opt.cons_frames) : 0;
    // cand[h][c][k]: the identity frame f's instance k would inherit from
    // history frame first + h, or -1.
    std::vector<std::vector<std::vector<int64_t>>> cand;
    for (size_t p = first; p < f; ++p) {
      const std::vector<ClassMatch> m =
          match_masks(warped_masks(norm[p], prev2curr(poses[p], poses[f]), opt.grid, opt.polygon),
                      cur, opt.pred_iou_thresh);
      std::vector<std::vector<int64_t>> per_class(nc);
      for (size_t c = 0; c < nc; ++c) {
        for (size_t k = 0; k < frames[f][c].size(); ++k) {
          const int src = m[c].tgt_to_src[k];
          per_class[c].push_back(src >= 0 ? t.ids[p][c][static_cast<size_t>(src)] : -1);
        }
      }
      cand.push_back(std::move(per_class));
    }
    for (size_t c = 0; c < nc; ++c) {
      const size_t n = frames[f][c].size();
      std::vector<int64_t> id(n, -1);
      std::vector<char> assigned(n, 0);
      std::unordered_set<int64_t> taken;
      std::vector<int> missing;                 // a list with repeats, as theirs
      for (size_t h = cand.size(); h-- > 0;) {  // nearest history frame first
        for (size_t k = 0; k < n; ++k) {
          if (assigned[k]) continue;
          const int64_t g = cand[h][c][k];
          if (g != -1 && !taken.count(g)) {
            id[k] = g;
            assigned[k] = 1;
            taken.insert(g);
            t.order[f][c].push_back(static_cast<int>(k));
            auto it = std::find(missing.begin(), missing.end(), static_cast<int>(k));
            if (it != missing.end()) missing.erase(it);
          } else {
            missing.push_back(static_cast<int>(k));
          }
        }
      }
      for (int k : missing) {
        const auto ku = static_cast<size_t>(k);
        if (assigned[ku]) continue;
        id[ku] = t.num_tracks[c]++;
        assigned[ku] = 1;
        t.order[f][c].push_back(k);
      }
      t.ids[f][c] = std::move(id);
    }
  }
  return t;
}

}  // namespace dtcl::eval
