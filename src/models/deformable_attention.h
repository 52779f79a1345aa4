// Multi-scale deformable attention modules around ops::ms_deform_attn:
//  - MsDeformAttention: the decoder's cross-attention on the BEV
//    (BEVFormer CustomMSDeformableAttention, model.md §4.1) — also used as
//    BEVFormer's deformable spatial cross-attention core;
//  - TemporalSelfAttention: BEVFormer's self-attention over the stacked
//    (previous, current) BEV (model.md §3.2), used by the encoder and by the
//    self-attention temporal-fusion baseline.
//
//   auto attn = MsDeformAttention(MsDeformAttentionOptions(256).num_heads(8).num_points(4));
//   auto out = attn->forward(query, query_pos, ref /*[B,Q,2]*/, bev /*[B,HW,C]*/, shapes, starts);
#pragma once

#include <torch/torch.h>

#include "models/dropout.h"
#include "models/linear.h"
#include "ops/kernel_impl.h"

namespace dtcl::models {

/// Sampling-offset bias of mmcv's deformable attention: head h points along
/// angle 2πh/H, scaled so max |component| = 1, times (point index + 1).
/// → float [heads, groups, points, 2] flattened to heads·groups·points·2.
torch::Tensor deform_offset_bias_init(int64_t heads, int64_t groups, int64_t points);

/// mmcv's init of the deformable-attention Linears, in this order (the RNG
/// stream, and so every seeded model, depends on it):
///   - if `sampling_offsets` is not empty: its weight 0 and its bias
///     deform_offset_bias_init(heads, groups, points), then
///     `attention_weights` weight and bias 0;
///   - each of `projections` in turn (empty ones skipped): xavier-uniform
///     weight, zero bias.
/// Call under torch::NoGradGuard (reset_parameters does).
void init_deform_attention(const Linear& sampling_offsets, const Linear& attention_weights,
                           int64_t heads, int64_t groups, int64_t points,
                           std::initializer_list<const Linear*> projections);

/// The modules of every deformable attention, under mmcv's names:
/// sampling_offsets and attention_weights (from the query), value_proj,
/// output_proj and the dropout. Each attention derives from it and
/// registers them with register_projections.
class DeformAttentionModule : public torch::nn::Module {
 public:
  Linear sampling_offsets{nullptr}, attention_weights{nullptr}, value_proj{nullptr},
      out_proj{nullptr};
  Dropout drop{nullptr};

 protected:
  /// Builds and registers, in this order (the parameter order and the RNG
  /// draws of the default Linear init): sampling_offsets query_dims →
  /// `offsets` (none when 0), attention_weights query_dims → `weights`,
  /// value_proj and output_proj embed_dims → embed_dims (output_proj only
  /// with `output_proj`), drop.
  void register_projections(int64_t query_dims, int64_t offsets, int64_t weights,
                            int64_t embed_dims, bool output_proj, double dropout);
};

struct MsDeformAttentionOptions {
  explicit MsDeformAttentionOptions(int64_t embed_dims) : embed_dims_(embed_dims) {}
  TORCH_ARG(int64_t, embed_dims);
  TORCH_ARG(int64_t, num_heads) = 8;
  TORCH_ARG(int64_t, num_levels) = 1;
  TORCH_ARG(int64_t, num_points) = 4;
  TORCH_ARG(double, dropout) = 0.1;
  /// Add the residual (query) inside; BEVFormer's SCA does its own.
  TORCH_ARG(bool, residual) = true;
  /// Output projection inside (the SCA core has none of its own).
  TORCH_ARG(bool, output_proj) = true;
  TORCH_ARG(ops::KernelImpl, impl) = ops::KernelImpl::kAuto;
};

class MsDeformAttentionImpl : public DeformAttentionModule {
 public:
  explicit MsDeformAttentionImpl(const MsDeformAttentionOptions& options);
  void reset_parameters();
  /// query, query_pos: [B, Q, C] (query_pos may be undefined);
  /// reference_points: [B, Q, R, 2] normalised (x, y) — R anchors, the points
  /// are split evenly over them (R = 1 for the decoder), or [B, Q, 2];
  /// value: [B, S, C]; spatial_shapes int64 [L, 2]; level_start_index [L].
  /// key_padding of value is not supported (no padding in our BEVs).
  /// → [B, Q, C] (with residual: query + dropout(out)).
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& query_pos,
                        const torch::Tensor& reference_points, const torch::Tensor& value,
                        const torch::Tensor& spatial_shapes,
                        const torch::Tensor& level_start_index);

 private:
  MsDeformAttentionOptions options_;
};
TORCH_MODULE(MsDeformAttention);

struct TemporalSelfAttentionOptions {
  explicit TemporalSelfAttentionOptions(int64_t embed_dims) : embed_dims_(embed_dims) {}
  TORCH_ARG(int64_t, embed_dims);
  TORCH_ARG(int64_t, num_heads) = 8;
  TORCH_ARG(int64_t, num_points) = 4;
  TORCH_ARG(double, dropout) = 0.1;
  TORCH_ARG(ops::KernelImpl, impl) = ops::KernelImpl::kAuto;
};

/// num_bev_queue = 2, one level. Offsets / weights from
/// concat(value_0, query + pos) (2C), softmax over points per (head, queue),
/// outputs of the two queues averaged → Linear → dropout → + query.
class TemporalSelfAttentionImpl : public DeformAttentionModule {
 public:
  explicit TemporalSelfAttentionImpl(const TemporalSelfAttentionOptions& options);
  void reset_parameters();
  /// query, query_pos: [B, H·W, C] (pos may be undefined); prev_bev: aligned
  /// previous BEV [B, H·W, C] or undefined (then the current query is used
  /// for both queues); bev_h, bev_w the grid. → [B, H·W, C].
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& query_pos,
                        const torch::Tensor& prev_bev, int64_t bev_h, int64_t bev_w);

 private:
  TemporalSelfAttentionOptions options_;
};
TORCH_MODULE(TemporalSelfAttention);

/// BEV cell centres ((j + 0.5)/W, (i + 0.5)/H), row-major → [H·W, 2] (x, y).
torch::Tensor bev_cell_centres(int64_t bev_h, int64_t bev_w, const torch::TensorOptions& o);

}  // namespace dtcl::models
