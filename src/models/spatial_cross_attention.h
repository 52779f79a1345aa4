// Spatial cross-attention from BEV queries to the camera features through
// pillar anchors projected with model2img (model.md §3.2):
//  - kGkt: MapTR's GeometryKernelAttention — every projected anchor is one
//    head that reads a fixed kh×kw window of integer taps (ops::gkt_sample),
//    weights softmaxed over the taps;
//  - kDeformable: BEVFormer's MSDeformableAttention3D — learned offsets
//    around each projected anchor, bilinear sampling (ops::ms_deform_attn).
// Both average over the cameras a query hits, then output Linear, dropout and
// residual.
//
//   auto sca = SpatialCrossAttention(SpatialCrossAttentionOptions(256, 4));
//   auto bev = sca->forward(query, camera_values, proj);
#pragma once

#include <torch/torch.h>

#include <vector>

#include "models/deformable_attention.h"
#include "models/linear.h"
#include "ops/kernel_impl.h"

namespace dtcl::models {

enum class SamplingKind { kGkt, kDeformable };

/// The projection of the BEV pillar anchors into every camera.
struct PillarProjection {
  /// float [B, N, Q, Z, 2] normalised image (x, y); finite (clamped).
  torch::Tensor uv;
  /// bool [B, N, Q]: any anchor in front of the camera and inside the image.
  torch::Tensor hit;
};

/// Pillar anchors of each BEV cell in metres → float [Q, Z, 3] (x, y, z),
/// x = xmin + (j + 0.5)/W·(xmax − xmin), y likewise with rows, z = zmin +
/// (k + 0.5)/Z·(zmax − zmin).
torch::Tensor pillar_anchors(int64_t bev_h, int64_t bev_w, int64_t num_z,
                             const std::vector<double>& pc_range /*xmin,ymin,xmax,ymax*/,
                             const std::vector<double>& z_range, const torch::TensorOptions& o);

/// anchors [Q, Z, 3] metres, model2img [B, N, 4, 4] → projection onto images
/// of img_h × img_w pixels (valid: depth > 1e-5 and 0 < u, v < 1).
PillarProjection project_pillars(const torch::Tensor& anchors, const torch::Tensor& model2img,
                                 int64_t img_h, int64_t img_w);

struct SpatialCrossAttentionOptions {
  SpatialCrossAttentionOptions(int64_t embed_dims, int64_t num_anchors)
      : embed_dims_(embed_dims), num_anchors_(num_anchors) {}
  TORCH_ARG(int64_t, embed_dims);
  /// Z anchors per pillar (GKT: also the number of heads).
  TORCH_ARG(int64_t, num_anchors);
  TORCH_ARG(SamplingKind, kind) = SamplingKind::kGkt;
  TORCH_ARG(int64_t, num_levels) = 1;
  TORCH_ARG(int64_t, kernel_h) = 3;
  TORCH_ARG(int64_t, kernel_w) = 5;
  /// Deformable: heads and points (points split over anchors).
  TORCH_ARG(int64_t, num_heads) = 8;
  TORCH_ARG(int64_t, num_points) = 8;
  TORCH_ARG(double, dropout) = 0.1;
  TORCH_ARG(ops::KernelImpl, impl) = ops::KernelImpl::kAuto;
};

class SpatialCrossAttentionImpl : public DeformAttentionModule {
 public:
  explicit SpatialCrossAttentionImpl(const SpatialCrossAttentionOptions& options);
  void reset_parameters();
  /// query [B, Q, C]; value [B·N, S, C] camera tokens (levels concatenated,
  /// camera / level embeddings added); spatial_shapes int64 [L, 2];
  /// level_start_index int64 [L]; proj from project_pillars. → [B, Q, C].
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& value,
                        const torch::Tensor& spatial_shapes, const torch::Tensor& level_start_index,
                        const PillarProjection& proj);

 private:
  SpatialCrossAttentionOptions options_;
};
TORCH_MODULE(SpatialCrossAttention);

}  // namespace dtcl::models
