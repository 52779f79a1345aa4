// Track identities for one scene, built as MapTracker builds them for C-mAP
// (woodfrog/maptracker, tools/tracking/):
//
// * ground truth (prepare_gt_tracks.py): each frame's GT is matched to the
//   previous frame's GT warped into it (mask IoU > 0.01); a matched
//   instance inherits the previous identity, any other gets a new one.
// * predictions of a model without identities (prepare_pred_tracks.py):
//   each frame's predictions are matched (mask IoU > 0.001) to each of the
//   last `cons_frames` frames' predictions warped into it; nearest frame
//   first, an instance takes the identity of its match there unless another
//   instance of this frame took it already; instances matched nowhere get
//   new identities in index order.
//
// Identities are per class and count from 0 in each scene. Instances are
// the frame's lines of one class, resampled (MapTracker: 20 points), in
// metres. Frames are given in time order.
//
//   SceneTracks t = gt_track_ids(frames, poses, opt);
//   int64_t id = t.ids[f][c][k];    // frame f, class c, k-th instance
//   // prediction tracks list frame f's instances in MapTracker's output
//   // order: t.order[f][c] = {k0, k1, ...}
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry/polyline.h"
#include "eval/consistency/instance_raster.h"
#include "eval/frame_sequence.h"

namespace dtcl::eval {

/// Instances of one frame per class.
using ClassLines = std::vector<std::vector<Polyline>>;

struct TrackOptions {
  RasterGrid grid;
  /// polygon[c]: class c is rasterised as a filled polygon.
  std::vector<bool> polygon;
  /// prepare_gt_tracks.py: find_matchings(..., thresh=0.01).
  double gt_iou_thresh = 0.01;
  /// prepare_pred_tracks.py: find_matchings_iou(..., thresh=0.001).
  double pred_iou_thresh = 0.001;
  /// prepare_pred_tracks.py --cons_frames (default 5).
  int cons_frames = 5;
  /// VectorizeMap.normalize_line divides by roi_size + 1e-5 (GT only).
  double gt_normalize_eps = 1e-5;
};

struct SceneTracks {
  /// ids[f][c][k]: identity of frame f's k-th instance of class c.
  std::vector<std::vector<std::vector<int64_t>>> ids;
  /// order[f][c]: frame f's class-c instances in the order MapTracker
  /// writes them (the order its identities were assigned in).
  std::vector<std::vector<std::vector<int>>> order;
  /// Identities used per class.
  std::vector<int64_t> num_tracks;
};

/// Ground-truth tracks of one scene (consecutive frames only).
SceneTracks gt_track_ids(const std::vector<ClassLines>& frames, const std::vector<FramePose>& poses,
                         const TrackOptions& opt);

/// Prediction tracks of one scene (history of opt.cons_frames frames).
SceneTracks pred_track_ids(const std::vector<ClassLines>& frames,
                           const std::vector<FramePose>& poses, const TrackOptions& opt);

}  // namespace dtcl::eval
