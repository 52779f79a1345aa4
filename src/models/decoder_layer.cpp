#include "models/decoder_layer.h"

#include <cmath>

#include "ops/chunked_attention.h"
#include "ops/linear.h"

namespace dtcl::models {

namespace nn = torch::nn;

torch::Tensor hybrid_attention_mask(const QueryGroups& g, int64_t rep, const torch::Device& d) {
  if (g.num_total <= g.num_o2o || g.num_o2o == 0) return {};
  auto inst = torch::arange(g.num_total * rep, torch::TensorOptions().device(d)) / rep;
  auto group = inst >= g.num_o2o;
  return group.unsqueeze(1) != group.unsqueeze(0);
}

MapDecoderLayerImpl::MapDecoderLayerImpl(const MapDecoderLayerOptions& o) : options_(o) {
  const int64_t C = o.embed_dims();
  self_attn = register_module(
      "self_attn",
      nn::MultiheadAttention(nn::MultiheadAttentionOptions(C, o.num_heads()).dropout(o.dropout())));
  norm1 = register_module("norm1", nn::LayerNorm(nn::LayerNormOptions({C})));
  if (o.decoupled()) {
    point_attn = register_module(
        "point_attn", nn::MultiheadAttention(
                          nn::MultiheadAttentionOptions(C, o.num_heads()).dropout(o.dropout())));
    norm_point = register_module("norm_point", nn::LayerNorm(nn::LayerNormOptions({C})));
  }
  cross_attn = register_module("cross_attn", MsDeformAttention(MsDeformAttentionOptions(C)
                                                                   .num_heads(o.num_heads())
                                                                   .num_points(o.num_points())
                                                                   .dropout(o.dropout())));
  norm2 = register_module("norm2", nn::LayerNorm(nn::LayerNormOptions({C})));
  ffn = register_module("ffn", Ffn(FfnOptions(C, o.ffn_dims()).dropout(o.dropout())));
  norm3 = register_module("norm3", nn::LayerNorm(nn::LayerNormOptions({C})));
  drop = register_module("drop", Dropout(o.dropout()));
}

torch::Tensor multi_head_attention(const nn::MultiheadAttentionImpl& attn, const torch::Tensor& qk,
                                   const torch::Tensor& value, const torch::Tensor& blocked,
                                   bool training, ops::KernelImpl impl) {
  const int64_t S = qk.size(0), N = qk.size(1), C = qk.size(2);
  const int64_t H = attn.options.num_heads(), Dh = C / H;
  TORCH_CHECK(value.sizes() == qk.sizes(), "multi_head_attention: expected value ", qk.sizes(),
              ", got ", value.sizes());
  const torch::Tensor& w = attn.in_proj_weight;
  const torch::Tensor& b = attn.in_proj_bias;
  // Query and key share their input: one [2C] projection (the rows of
  // in_proj_weight in torch's q, k, v order).
  const auto qk_proj = ops::linear(qk, w.narrow(0, 0, 2 * C), b.narrow(0, 0, 2 * C));
  const auto v = ops::linear(value, w.narrow(0, 2 * C, C), b.narrow(0, 2 * C, C));
  const auto heads = [&](const torch::Tensor& t) {
    return t.contiguous().view({S, N * H, Dh}).transpose(0, 1);  // [N·H, S, Dh]
  };
  const auto q = heads(qk_proj.narrow(2, 0, C) * (1.0 / std::sqrt(static_cast<double>(Dh))));
  const auto k = heads(qk_proj.narrow(2, C, C));
  // [N·H, S, Dh]; the tiled kernel never holds the [N·H, S, S] scores (MapTR-v1's
  // joint attention over 350 x 20 queries: 1.57 GB per layer).
  const auto attended =
      ops::chunked_attention(q, k, heads(v), blocked, attn.options.dropout(), training, impl);
  const auto out = attended.transpose(0, 1).contiguous().view({S, N, C});
  return ops::linear(out, attn.out_proj->weight, attn.out_proj->bias);
}

torch::Tensor MapDecoderLayerImpl::attend(nn::MultiheadAttention& attn, const torch::Tensor& x,
                                          const torch::Tensor& pos, const torch::Tensor& mask) {
  auto qk = pos.defined() ? x + pos : x;
  return x +
         drop(multi_head_attention(*attn, qk, x, mask, is_training(), options_.attention_impl()));
}

torch::Tensor MapDecoderLayerImpl::forward(const torch::Tensor& query,
                                           const torch::Tensor& query_pos,
                                           const torch::Tensor& reference_points,
                                           const torch::Tensor& bev,
                                           const torch::Tensor& spatial_shapes,
                                           const torch::Tensor& level_start_index,
                                           const QueryGroups& groups) {
  const int64_t B = query.size(0), T = query.size(1), C = options_.embed_dims();
  TORCH_CHECK(query.dim() == 3 && query.size(2) == C, "MapDecoderLayer: expected query [B, T, ", C,
              "], got ", query.sizes());
  torch::Tensor x;
  if (!options_.decoupled()) {
    auto mask =
        hybrid_attention_mask(groups, T / std::max<int64_t>(groups.num_total, 1), query.device());
    x = attend(self_attn, query.transpose(0, 1), query_pos.transpose(0, 1), mask).transpose(0, 1);
    x = norm1(x);
  } else {
    const int64_t P = options_.points_per_instance(), I = T / P;
    TORCH_CHECK(I * P == T, "MapDecoderLayer: ", T, " queries are not instances of ", P, " points");
    // Inter-instance: sequences over instances, one per (sample, point index).
    auto to_inst = [&](const torch::Tensor& t) {
      return t.reshape({B, I, P, C}).permute({1, 0, 2, 3}).reshape({I, B * P, C});
    };
    auto from_inst = [&](const torch::Tensor& t) {
      return t.reshape({I, B, P, C}).permute({1, 0, 2, 3}).reshape({B, T, C});
    };
    auto mask = hybrid_attention_mask(groups, 1, query.device());
    x = norm1(from_inst(attend(self_attn, to_inst(query), to_inst(query_pos), mask)));
    // Intra-instance: sequences over the points of one instance.
    auto to_pts = [&](const torch::Tensor& t) { return t.reshape({B * I, P, C}).transpose(0, 1); };
    auto y = attend(point_attn, to_pts(x), to_pts(query_pos), {});
    x = norm_point(y.transpose(0, 1).reshape({B, T, C}));
  }
  x = norm2(cross_attn(x, query_pos, reference_points, bev, spatial_shapes, level_start_index));
  return norm3(ffn(x));
}

}  // namespace dtcl::models
