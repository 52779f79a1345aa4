// DTCLMapper-l view transformer: Lift-Splat-Shoot with a camera-aware
// DepthNet (model.md §3.3). Per camera feature map: depth distribution over
// D bins × context features, lifted along the frustum rays, summed into a
// BEV grid by ops::bev_pool_depth (depth × context accumulated straight into
// the voxels, BEVPoolv2), then a downsampling block to the BEV size.
//
// Two camera geometries (LssOptions::geometry, config
// model.view_transformer.lss.geometry):
//   kModelFrame — rays through K⁻¹ at the network input resolution and
//     cam2model (each camera through its own ego pose, like the other
//     encoders' projections); camera vector from the same K and cam2model.
//   kMapTRv2 — MapTRv2's (v2 modules/encoder.py get_geometry_v1 /
//     get_mlp_input): undo img_aug, original K⁻¹, the static cam2ego, then
//     ego → model frame through model2ego, ignoring the ego motion between
//     the camera and key-frame timestamps; camera vector from the original
//     K, img_aug and cam2ego.
//
//   auto lss = Lss(LssOptions(256, 200, 100, pc_range));
//   LssCameraInputs cams{intrinsics, cam2model, img_aug, cam_intrinsics, cam2ego, model2ego};
//   LssOutput o = lss->forward(feats, cams, img_h, img_w);
#pragma once

#include <torch/torch.h>

#include <vector>

#include "models/model_config.h"
#include "ops/kernel_impl.h"

namespace dtcl::data {
struct ModelDataSpec;
}

namespace dtcl::models {

/// Integer voxel (x, y, z) of points [..., 3] metres: (pts − lo) / cell
/// floored, or truncated toward zero with `truncate` (MapTRv2's `.long()`).
/// int64 [..., 3].
torch::Tensor lss_voxel_index(const torch::Tensor& pts, const torch::Tensor& lo,
                              const torch::Tensor& cell, bool truncate);

struct LssOptions {
  LssOptions(int64_t embed_dims, int64_t bev_h, int64_t bev_w, std::vector<double> pc_range)
      : embed_dims_(embed_dims), bev_h_(bev_h), bev_w_(bev_w), pc_range_(std::move(pc_range)) {}
  /// `model.view_transformer.lss` at `embed_dims` channels on the data's
  /// BEV grid and range.
  static LssOptions from(const LssConfig& lss, int64_t embed_dims, const data::ModelDataSpec& data);
  TORCH_ARG(int64_t, embed_dims);
  TORCH_ARG(int64_t, bev_h);
  TORCH_ARG(int64_t, bev_w);
  TORCH_ARG(std::vector<double>, pc_range);
  /// Depth bins [min, max, step] metres → D = (max − min)/step bins.
  TORCH_ARG(std::vector<double>, dbound) = std::vector<double>{1.0, 35.0, 0.5};
  TORCH_ARG(std::vector<double>, z_range) = std::vector<double>{-10.0, 10.0};
  /// Pool at (bev_h·ds) × (bev_w·ds), then a stride-ds conv block.
  TORCH_ARG(int64_t, downsample) = 2;
  TORCH_ARG(int64_t, aspp_mid) = 96;
  /// Voxel index of a frustum point: false = floor((p − lo) / cell); true =
  /// truncation toward zero, MapTRv2's `.long()` (a point up to one cell
  /// below the range's lower bound then lands in cell 0).
  TORCH_ARG(bool, truncate_voxel_index) = false;
  /// Camera geometry of the frustum and the DepthNet camera vector.
  TORCH_ARG(LssGeometry, geometry) = LssGeometry::kModelFrame;
  TORCH_ARG(ops::KernelImpl, impl) = ops::KernelImpl::kAuto;
};

/// The camera inputs of one frame (the data::FrameBatch fields of the same
/// names). kModelFrame reads the first three, kMapTRv2 the last four.
struct LssCameraInputs {
  torch::Tensor intrinsics;      ///< [B, N, 3, 3] at the network input resolution
  torch::Tensor cam2model;       ///< [B, N, 4, 4] camera → model frame
  torch::Tensor img_aug;         ///< [B, N, 4, 4] original pixels → input pixels
  torch::Tensor cam_intrinsics;  ///< [B, N, 3, 3] at the original resolution
  torch::Tensor cam2ego;         ///< [B, N, 4, 4] static camera → ego
  torch::Tensor model2ego;       ///< [B, 4, 4] model frame → ego (lidar2ego)
};

struct LssOutput {
  torch::Tensor bev;    ///< [B, C, bev_h, bev_w]
  torch::Tensor depth;  ///< [B, N, D, h, w] softmax over bins
};

/// ASPP (rates 1, 6, 12, 18 + image pooling) as in MapTRv2's DepthNet.
class AsppImpl : public torch::nn::Module {
 public:
  AsppImpl(int64_t in, int64_t mid);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::ModuleList branches{nullptr};
  torch::nn::Sequential pool{nullptr}, project{nullptr};
};
TORCH_MODULE(Aspp);

class DepthNetImpl : public torch::nn::Module {
 public:
  DepthNetImpl(int64_t in, int64_t mid, int64_t context, int64_t depth, int64_t aspp_mid);
  /// x [M, in, h, w]; cam [M, 22] camera vector → (depth logits [M, D, h, w],
  /// context [M, context, h, w]).
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x, const torch::Tensor& cam);
  torch::nn::Sequential reduce{nullptr}, depth_se{nullptr}, context_se{nullptr},
      depth_blocks{nullptr};
  torch::nn::BatchNorm1d cam_bn{nullptr};
  torch::nn::Sequential depth_mlp{nullptr}, context_mlp{nullptr};
  torch::nn::Conv2d context_conv{nullptr}, depth_conv{nullptr};
  Aspp aspp{nullptr};
};
TORCH_MODULE(DepthNet);

/// The 22-d camera vector of MapTRv2's DepthNet: fx, fy, cx, cy, img_aug
/// 2×2 + translation (6), camera extrinsics 3×4 (12). Inputs [B, N, ...] →
/// [B·N, 22]. kModelFrame passes (intrinsics, img_aug, cam2model), kMapTRv2
/// (cam_intrinsics, img_aug, cam2ego) as v2's get_mlp_input(camera2ego,
/// camera_intrinsics, ...); the img_aug entries' order differs from v2's
/// (a00 a01 t0 a10 a11 t1), which the checkpoint converter absorbs.
torch::Tensor lss_camera_vector(const torch::Tensor& intrinsics, const torch::Tensor& img_aug,
                                const torch::Tensor& cam2model);

/// Frustum points in the model frame: pixel grid linspace(0, W−1, w) ×
/// linspace(0, H−1, h) × depth bins → [B, N, D, h, w, 3] metres, through
/// K⁻¹ (intrinsics at the resolution of the augmented image, i.e. img_aug is
/// already folded in) and cam2model.
torch::Tensor lss_frustum_points(const torch::Tensor& intrinsics, const torch::Tensor& cam2model,
                                 const torch::Tensor& depths, int64_t h, int64_t w, int64_t img_h,
                                 int64_t img_w);

/// MapTRv2's frustum (v2 modules/encoder.py get_geometry_v1, same operation
/// order): the same pixel grid × depths, minus img_aug's translation, times
/// img_aug's inverse 3×3, (u·d, v·d, d), times cam2ego rotation · K⁻¹ (K the
/// original cam_intrinsics), plus cam2ego translation, minus model2ego
/// translation, times model2ego's inverse rotation → [B, N, D, h, w, 3]
/// metres in the model frame. cam_intrinsics [B, N, 3, 3], img_aug and
/// cam2ego [B, N, 4, 4], model2ego [B, 4, 4].
torch::Tensor lss_frustum_points_maptrv2(const torch::Tensor& cam_intrinsics,
                                         const torch::Tensor& img_aug, const torch::Tensor& cam2ego,
                                         const torch::Tensor& model2ego,
                                         const torch::Tensor& depths, int64_t h, int64_t w,
                                         int64_t img_h, int64_t img_w);

class LssImpl : public torch::nn::Module {
 public:
  explicit LssImpl(const LssOptions& options);
  int64_t num_depth_bins() const { return num_bins_; }
  /// feats [B, N, C, h, w]; `cams` the frame's camera inputs (the fields
  /// options().geometry() reads must be defined); img_h × img_w the network
  /// input size (padded).
  LssOutput forward(const torch::Tensor& feats, const LssCameraInputs& cams, int64_t img_h,
                    int64_t img_w);
  const LssOptions& options() const { return options_; }
  DepthNet depthnet{nullptr};
  torch::nn::Sequential downsample{nullptr};

 private:
  LssOptions options_;
  int64_t num_bins_;
};
TORCH_MODULE(Lss);

}  // namespace dtcl::models
