// Batch: the typed tensors one training / evaluation step consumes.
// Produced by the loader from data::Sample (data/sample.h); every field
// documents dtype, shape and frame. B = batch size, N = cameras, K = history
// frames, C = classes, P = points per instance, S = orderings per instance.
#pragma once

#include <ATen/Tensor.h>

#include <string>
#include <vector>

namespace dtcl::data {

/// Vector and raster ground truth of one frame, per sample.
struct MapTargets {
  /// labels[b]: int64 [G_b] class indices.
  std::vector<at::Tensor> labels;
  /// points[b]: float32 [G_b, S, P, 2], metres in the model frame, every
  /// equivalent ordering of each instance (open: forward + reversed; closed:
  /// one per vertex shift), padded to S with -10000.
  std::vector<at::Tensor> points;
  /// polyline_vertices[b]: float64 [V_b, 2], metres in the model frame, the
  /// clipped vertices of every instance before fixed-number sampling (what
  /// MapTR's LiDARInstanceLines receives), instances one after another;
  /// instance g is rows [polyline_starts[b][g], polyline_starts[b][g + 1]).
  std::vector<at::Tensor> polyline_vertices;
  /// polyline_starts[b]: int64 [G_b + 1], row offsets into polyline_vertices[b].
  std::vector<at::Tensor> polyline_starts;
  /// semantic_mask: int64 [B, H_bev, W_bev], 0 = background, class + 1.
  at::Tensor semantic_mask;
  /// instance_masks[b]: uint8 [M_b + 1, H_bev, W_bev]; channel 0 is empty,
  /// channel k the raster of raster-vector k (model.md §2.4).
  std::vector<at::Tensor> instance_masks;
  /// MapTRv2's auxiliary segmentation targets (data.aux_seg; undefined when
  /// off), one channel per class, 1 on the GT lines:
  /// bev_seg_mask uint8 [B, C, H_bev, W_bev] (row 0 = ymin, col 0 = xmin);
  /// pv_seg_mask uint8 [B, N, C, H / ds, W / ds] on the perspective feature
  /// grid of the padded images (ds = data.aux_seg.pv_down_sample).
  at::Tensor bev_seg_mask;
  at::Tensor pv_seg_mask;
};

/// The sensor inputs of one time step for B samples.
struct FrameBatch {
  /// float32 [B, N, 3, H, W], normalised RGB, padded to a multiple of 32.
  at::Tensor images;
  /// float32 [B, N, 4, 4], model frame → pixels of `images` (resize, crop
  /// and pad applied).
  at::Tensor model2img;
  /// float32 [B, N, 3, 3], intrinsics at the resolution of `images`.
  at::Tensor intrinsics;
  /// float32 [B, N, 4, 4], camera → model frame.
  at::Tensor cam2model;
  /// float32 [B, N, 4, 4], image augmentation (original pixels → `images`
  /// pixels: resize, crop, flip).
  at::Tensor img_aug;
  /// float32 [B, N, 3, 3], intrinsics at the original image resolution
  /// (before img_aug; MapTRv2's `camera_intrinsics`).
  at::Tensor cam_intrinsics;
  /// float32 [B, N, 4, 4], camera → ego: the static calibration, without
  /// the ego motion between the camera and key-frame timestamps that
  /// cam2model includes (MapTRv2's `camera2ego`).
  at::Tensor cam2ego;
  /// float32 [B, 4, 4], model frame → ego at the key frame (nuScenes:
  /// LIDAR_TOP → ego, MapTRv2's `lidar2ego`; Argoverse 2: identity).
  at::Tensor model2ego;
  /// float32 [B, 18], MapTR's can_bus vector as the network sees it
  /// (data/can_bus.h: [0:3] and [17] are deltas to the previous frame,
  /// zero without one, as in model.md §2.2; [7:16] the CAN signals).
  at::Tensor can_bus;
  /// float32 [B, N, H, W], LiDAR depth in metres at `images` resolution
  /// (nearest return, 0 = none). Undefined unless depth supervision is on.
  at::Tensor depth;
  MapTargets targets;
  std::vector<std::string> tokens;
};

struct Batch {
  FrameBatch current;
  /// history[k]: the frames k+1 steps back (same layout as `current`).
  std::vector<FrameBatch> history;
  /// float32 [B, K, 4, 4], history model frame → current model frame.
  at::Tensor history2current;
  /// float32 [B, K, 3, 3], the SE(2) part of history2current.
  at::Tensor history2current_se2;

  int64_t batch_size() const { return current.images.defined() ? current.images.size(0) : 0; }
};

}  // namespace dtcl::data
