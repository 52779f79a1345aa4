// One MapTR decoder layer (post-norm, model.md §4.1):
//   joint:     self-attn over all point queries → LN → deformable cross-attn
//              on the BEV → LN → FFN → LN;
//   decoupled: MapTRv2 — inter-instance self-attn (per point index, across
//              instances; the hybrid block mask applies here) → LN →
//              intra-instance self-attn (across the points of one instance)
//              → LN → cross-attn → LN → FFN → LN.
//
//   auto layer = MapDecoderLayer(MapDecoderLayerOptions(256));
//   auto out = layer->forward(query, query_pos, ref, bev, shapes, starts, groups);
#pragma once

#include <torch/torch.h>

#include "models/blocks.h"
#include "models/deformable_attention.h"
#include "ops/kernel_impl.h"

namespace dtcl::models {

struct MapDecoderLayerOptions {
  explicit MapDecoderLayerOptions(int64_t embed_dims) : embed_dims_(embed_dims) {}
  TORCH_ARG(int64_t, embed_dims);
  TORCH_ARG(int64_t, num_heads) = 8;
  TORCH_ARG(int64_t, num_points) = 4;
  TORCH_ARG(int64_t, ffn_dims) = 512;
  TORCH_ARG(double, dropout) = 0.1;
  TORCH_ARG(bool, decoupled) = false;
  /// Points per instance (the decoupled attention needs the grouping).
  TORCH_ARG(int64_t, points_per_instance) = 20;
  /// The self-attentions' ops::chunked_attention: kAuto = the tiled kernel
  /// on CPU, kReference = the plain formula.
  TORCH_ARG(ops::KernelImpl, attention_impl) = ops::KernelImpl::kAuto;
};

/// Query grouping for the hybrid block-diagonal mask: instances [0, o2o) form
/// the one-to-one group, [o2o, total) the one-to-many group.
struct QueryGroups {
  int64_t num_o2o = 0;    ///< one-to-one instances
  int64_t num_total = 0;  ///< all instances (o2o + o2m)
};

/// Block-diagonal self-attention mask: bool [n·rep, n·rep], true = blocked,
/// where instance index = token / rep. Undefined when there is one group.
torch::Tensor hybrid_attention_mask(const QueryGroups& g, int64_t rep, const torch::Device& d);

/// torch::nn::MultiheadAttention's forward (sequence-first, no key padding,
/// no weights returned) with its parameters, where query and key are the
/// same tensor `qk` ([S, N, C]) and `value` is [S, N, C]: the projections
/// through ops::linear, `blocked` (bool [S, S], true = masked; may be
/// undefined) set to -inf before the softmax, attention dropout when
/// `training`; the attention itself through ops::chunked_attention with
/// `impl` (kReference: the plain [N·H, S, S] formula). → [S, N, C].
torch::Tensor multi_head_attention(const torch::nn::MultiheadAttentionImpl& attn,
                                   const torch::Tensor& qk, const torch::Tensor& value,
                                   const torch::Tensor& blocked, bool training,
                                   ops::KernelImpl impl = ops::KernelImpl::kAuto);

class MapDecoderLayerImpl : public torch::nn::Module {
 public:
  explicit MapDecoderLayerImpl(const MapDecoderLayerOptions& options);
  /// query, query_pos: [B, I·P, C] (I instances × P points, instance-major);
  /// reference_points [B, I·P, 2] normalised (x, y); bev [B, H·W, C];
  /// spatial_shapes int64 [1, 2] (H, W); level_start_index int64 [1].
  /// → [B, I·P, C].
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& query_pos,
                        const torch::Tensor& reference_points, const torch::Tensor& bev,
                        const torch::Tensor& spatial_shapes, const torch::Tensor& level_start_index,
                        const QueryGroups& groups);

  torch::nn::MultiheadAttention self_attn{nullptr}, point_attn{nullptr};
  MsDeformAttention cross_attn{nullptr};
  Ffn ffn{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr}, norm_point{nullptr};
  Dropout drop{nullptr};

 private:
  /// x [S, N, C] sequence-first, pos likewise.
  torch::Tensor attend(torch::nn::MultiheadAttention& attn, const torch::Tensor& x,
                       const torch::Tensor& pos, const torch::Tensor& mask);
  MapDecoderLayerOptions options_;
};
TORCH_MODULE(MapDecoderLayer);

}  // namespace dtcl::models
