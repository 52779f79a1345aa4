// DTCLMapper-b BEV encoder (BEVFormer-style, model.md §3.2): learned BEV
// queries + can_bus MLP, learned positional encoding, then per layer
// temporal self-attention → LN → spatial cross-attention (GKT taps or
// BEVFormer deformable sampling) → LN → FFN → LN.
//
//   auto enc = BevFormerEncoder(BevFormerEncoderOptions(256, 200, 100, pc_range));
//   torch::Tensor bev = enc->forward(feats, model2img, img_h, img_w, can_bus);  // [B, HW, C]
#pragma once

#include <torch/torch.h>

#include <vector>

#include "models/blocks.h"
#include "models/deformable_attention.h"
#include "models/spatial_cross_attention.h"

namespace dtcl::data {
struct ModelDataSpec;
}

namespace dtcl::models {

struct GktConfig;
struct BevFormerConfig;

struct BevFormerEncoderOptions {
  BevFormerEncoderOptions(int64_t embed_dims, int64_t bev_h, int64_t bev_w,
                          std::vector<double> pc_range)
      : embed_dims_(embed_dims), bev_h_(bev_h), bev_w_(bev_w), pc_range_(std::move(pc_range)) {}
  /// The GKT encoder of `model.view_transformer.gkt` (or the BEVFormer one
  /// of `.bevformer`) at `embed_dims` channels over `num_levels` FPN levels,
  /// on the data's BEV grid, range and cameras.
  static BevFormerEncoderOptions from(const GktConfig& gkt, int64_t embed_dims, int64_t num_levels,
                                      const data::ModelDataSpec& data);
  static BevFormerEncoderOptions from(const BevFormerConfig& bevformer, int64_t embed_dims,
                                      int64_t num_levels, const data::ModelDataSpec& data);
  TORCH_ARG(int64_t, embed_dims);
  TORCH_ARG(int64_t, bev_h);
  TORCH_ARG(int64_t, bev_w);
  /// Model-frame range [xmin, ymin, xmax, ymax] metres.
  TORCH_ARG(std::vector<double>, pc_range);
  TORCH_ARG(std::vector<double>, z_range) = std::vector<double>{-2.0, 2.0};
  TORCH_ARG(int64_t, num_layers) = 1;
  TORCH_ARG(int64_t, num_points_in_pillar) = 4;
  TORCH_ARG(int64_t, num_levels) = 1;
  TORCH_ARG(int64_t, num_cams) = 6;
  TORCH_ARG(int64_t, ffn_dims) = 512;
  TORCH_ARG(double, dropout) = 0.1;
  TORCH_ARG(bool, use_can_bus) = true;
  TORCH_ARG(SamplingKind, sampling) = SamplingKind::kGkt;
  TORCH_ARG(int64_t, kernel_h) = 3;
  TORCH_ARG(int64_t, kernel_w) = 5;
  TORCH_ARG(int64_t, tsa_heads) = 8;
  TORCH_ARG(int64_t, tsa_points) = 4;
  TORCH_ARG(int64_t, deform_heads) = 8;
  TORCH_ARG(int64_t, deform_points) = 8;
};

/// One post-norm encoder layer.
class BevFormerLayerImpl : public torch::nn::Module {
 public:
  explicit BevFormerLayerImpl(const BevFormerEncoderOptions& o);
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& bev_pos,
                        const torch::Tensor& value, const torch::Tensor& shapes,
                        const torch::Tensor& starts, const PillarProjection& proj);
  TemporalSelfAttention self_attn{nullptr};
  SpatialCrossAttention cross_attn{nullptr};
  Ffn ffn{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr};

 private:
  int64_t bev_h_, bev_w_;
};
TORCH_MODULE(BevFormerLayer);

class BevFormerEncoderImpl : public torch::nn::Module {
 public:
  explicit BevFormerEncoderImpl(const BevFormerEncoderOptions& options);
  void reset_parameters();
  /// feats[l]: float [B, N, C, h_l, w_l]; model2img float [B, N, 4, 4]
  /// (model frame → pixels of the img_h × img_w input); can_bus float [B, 18]
  /// (ignored when use_can_bus is off; may be undefined then).
  /// → BEV float [B, bev_h·bev_w, C] row-major (row 0 = ymin).
  torch::Tensor forward(const std::vector<torch::Tensor>& feats, const torch::Tensor& model2img,
                        int64_t img_h, int64_t img_w, const torch::Tensor& can_bus);

  torch::nn::Embedding bev_embedding{nullptr};
  LearnedPositionalEncoding positional_encoding{nullptr};
  Mlp can_bus_mlp{nullptr};
  torch::nn::LayerNorm can_bus_norm{nullptr};
  torch::Tensor cams_embeds, level_embeds;
  torch::nn::ModuleList layers{nullptr};

 private:
  BevFormerEncoderOptions options_;
};
TORCH_MODULE(BevFormerEncoder);

}  // namespace dtcl::models
