// Temporal-fusion baselines of the paper's "temporal fusion" table: the
// previous frame's BEV is warped into the current model frame with the exact
// SE(2) ego motion and fused with the current BEV either by BEVFormer's
// temporal self-attention or by a convolutional GRU. DTCLMapper itself uses
// consistency learning instead (fusion kind "none").
//
//   auto fuse = TemporalFusion(TemporalFusionOptions(256, 200, 100, pc_range).gru(true));
//   auto bev = fuse->forward(cur /*[B,C,H,W]*/, prev /*[B,C,H,W]*/, prev2cur /*[B,3,3]*/);
#pragma once

#include <torch/torch.h>

#include <vector>

#include "models/conv2d.h"
#include "models/deformable_attention.h"

namespace dtcl::data {
struct ModelDataSpec;
}

namespace dtcl::models {

struct FusionConfig;

/// Warps `prev` [B, C, H, W] (grid over pc_range, row 0 = ymin) into the
/// current frame: current cell centre p → prev2cur⁻¹·p → bilinear sample
/// (zeros outside). prev2cur float [B, 3, 3] SE(2) homogeneous.
torch::Tensor align_bev(const torch::Tensor& prev, const torch::Tensor& prev2cur,
                        const std::vector<double>& pc_range);

struct TemporalFusionOptions {
  TemporalFusionOptions(int64_t embed_dims, int64_t bev_h, int64_t bev_w,
                        std::vector<double> pc_range)
      : embed_dims_(embed_dims), bev_h_(bev_h), bev_w_(bev_w), pc_range_(std::move(pc_range)) {}
  /// The baseline of `model.fusion` (kind self_attention or gru) at
  /// `embed_dims` channels on the data's BEV grid and range.
  static TemporalFusionOptions from(const FusionConfig& fusion, int64_t embed_dims,
                                    const data::ModelDataSpec& data);
  TORCH_ARG(int64_t, embed_dims);
  TORCH_ARG(int64_t, bev_h);
  TORCH_ARG(int64_t, bev_w);
  TORCH_ARG(std::vector<double>, pc_range);
  /// false: temporal self-attention; true: ConvGRU.
  TORCH_ARG(bool, gru) = false;
  TORCH_ARG(int64_t, num_heads) = 8;
  TORCH_ARG(int64_t, num_points) = 4;
  TORCH_ARG(double, dropout) = 0.1;
};

class TemporalFusionImpl : public torch::nn::Module {
 public:
  explicit TemporalFusionImpl(const TemporalFusionOptions& options);
  /// cur, prev [B, C, H, W]; prev2cur [B, 3, 3] → fused [B, C, H, W]. An
  /// undefined prev returns cur fused with itself (scene start).
  torch::Tensor forward(const torch::Tensor& cur, const torch::Tensor& prev,
                        const torch::Tensor& prev2cur);

  TemporalSelfAttention attn{nullptr};
  torch::nn::LayerNorm norm{nullptr};
  Conv2d gates{nullptr}, candidate{nullptr};

 private:
  TemporalFusionOptions options_;
};
TORCH_MODULE(TemporalFusion);

}  // namespace dtcl::models
