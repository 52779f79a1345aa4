#include "models/deformable_attention.h"

#include <cmath>

#include "models/blocks.h"
#include "ops/ms_deform_attn.h"

namespace dtcl::models {

namespace nn = torch::nn;

torch::Tensor deform_offset_bias_init(int64_t heads, int64_t groups, int64_t points) {
  auto theta = torch::arange(heads, torch::kFloat) * (2.0 * M_PI / static_cast<double>(heads));
  auto grid = torch::stack({theta.cos(), theta.sin()}, -1);         // [H, 2]
  grid = grid / std::get<0>(grid.abs().max(-1, /*keepdim=*/true));  // max |c| = 1
  grid = grid.view({heads, 1, 1, 2}).repeat({1, groups, points, 1});
  auto scale = torch::arange(1, points + 1, torch::kFloat).view({1, 1, points, 1});
  return (grid * scale).flatten();
}

void init_deform_attention(const Linear& sampling_offsets, const Linear& attention_weights,
                           int64_t heads, int64_t groups, int64_t points,
                           std::initializer_list<const Linear*> projections) {
  if (sampling_offsets) {
    nn::init::zeros_(sampling_offsets->weight);
    sampling_offsets->bias.copy_(deform_offset_bias_init(heads, groups, points));
    nn::init::zeros_(attention_weights->weight);
    nn::init::zeros_(attention_weights->bias);
  }
  for (const Linear* lin : projections) {
    if (!*lin) continue;
    nn::init::xavier_uniform_((*lin)->weight);
    nn::init::zeros_((*lin)->bias);
  }
}

torch::Tensor bev_cell_centres(int64_t bev_h, int64_t bev_w, const torch::TensorOptions& o) {
  auto ys = (torch::arange(bev_h, o) + 0.5) / static_cast<double>(bev_h);
  auto xs = (torch::arange(bev_w, o) + 0.5) / static_cast<double>(bev_w);
  auto grid = torch::meshgrid({ys, xs}, "ij");
  return torch::stack({grid[1].flatten(), grid[0].flatten()}, -1);
}

void DeformAttentionModule::register_projections(int64_t query_dims, int64_t offsets,
                                                 int64_t weights, int64_t embed_dims,
                                                 bool output_proj, double dropout) {
  if (offsets > 0) {
    sampling_offsets = register_module("sampling_offsets", Linear(query_dims, offsets));
  }
  attention_weights = register_module("attention_weights", Linear(query_dims, weights));
  value_proj = register_module("value_proj", Linear(embed_dims, embed_dims));
  if (output_proj) out_proj = register_module("output_proj", Linear(embed_dims, embed_dims));
  drop = register_module("drop", Dropout(dropout));
}

MsDeformAttentionImpl::MsDeformAttentionImpl(const MsDeformAttentionOptions& o) : options_(o) {
  TORCH_CHECK(o.embed_dims() % o.num_heads() == 0, "MsDeformAttention: embed_dims ", o.embed_dims(),
              " not divisible by num_heads ", o.num_heads());
  const int64_t hlp = o.num_heads() * o.num_levels() * o.num_points();
  register_projections(o.embed_dims(), hlp * 2, hlp, o.embed_dims(), o.output_proj(), o.dropout());
  reset_parameters();
}

void MsDeformAttentionImpl::reset_parameters() {
  torch::NoGradGuard ng;
  init_deform_attention(sampling_offsets, attention_weights, options_.num_heads(),
                        options_.num_levels(), options_.num_points(),
                        {&value_proj, &out_proj});  // out_proj may be absent
}

torch::Tensor MsDeformAttentionImpl::forward(const torch::Tensor& query,
                                             const torch::Tensor& query_pos,
                                             const torch::Tensor& reference_points,
                                             const torch::Tensor& value,
                                             const torch::Tensor& spatial_shapes,
                                             const torch::Tensor& level_start_index) {
  const auto& o = options_;
  const int64_t B = query.size(0), Q = query.size(1), C = o.embed_dims();
  const int64_t H = o.num_heads(), L = o.num_levels(), P = o.num_points();
  TORCH_CHECK(query.dim() == 3 && query.size(2) == C, "MsDeformAttention: expected query [B, Q, ",
              C, "], got ", query.sizes());
  TORCH_CHECK(value.dim() == 3 && value.size(0) == B && value.size(2) == C,
              "MsDeformAttention: expected value [", B, ", S, ", C, "], got ", value.sizes());
  TORCH_CHECK(spatial_shapes.size(0) == L, "MsDeformAttention: expected ", L, " levels, got ",
              spatial_shapes.size(0));
  auto ref = reference_points.dim() == 3 ? reference_points.unsqueeze(2) : reference_points;
  TORCH_CHECK(ref.dim() == 4 && ref.size(0) == B && ref.size(1) == Q && ref.size(3) == 2,
              "MsDeformAttention: expected reference_points [B, Q, R, 2], got ",
              reference_points.sizes());
  const int64_t R = ref.size(2);
  TORCH_CHECK(P % R == 0, "MsDeformAttention: ", P, " points cannot be split over ", R, " anchors");
  auto q = query_pos.defined() ? query + query_pos : query;
  auto v = value_proj(value).view({B, value.size(1), H, C / H});
  auto offsets = sampling_offsets(q).view({B, Q, H, L, R, P / R, 2});
  auto weights = softmax_last(attention_weights(q).view({B, Q, H, L * P})).view({B, Q, H, L, P});
  // Offsets are in pixels of each level: divide by (W_l, H_l).
  auto wh = torch::stack({spatial_shapes.select(1, 1), spatial_shapes.select(1, 0)}, -1)
                .to(q.options())
                .view({1, 1, 1, L, 1, 1, 2});
  auto loc = ref.view({B, Q, 1, 1, R, 1, 2}) + offsets / wh;
  loc = loc.view({B, Q, H, L, P, 2});
  auto out = ops::ms_deform_attn(v, spatial_shapes, level_start_index, loc, weights, o.impl());
  if (out_proj) out = out_proj(out);
  out = drop(out);
  return o.residual() ? query + out : out;
}

TemporalSelfAttentionImpl::TemporalSelfAttentionImpl(const TemporalSelfAttentionOptions& o)
    : options_(o) {
  const int64_t C = o.embed_dims(), hp = o.num_heads() * 2 * o.num_points();
  // Offsets and weights read concat(value_0, query + pos): 2C inputs.
  register_projections(2 * C, hp * 2, hp, C, /*output_proj=*/true, o.dropout());
  reset_parameters();
}

void TemporalSelfAttentionImpl::reset_parameters() {
  torch::NoGradGuard ng;
  // The two BEV queues take the place of levels.
  init_deform_attention(sampling_offsets, attention_weights, options_.num_heads(), 2,
                        options_.num_points(), {&value_proj, &out_proj});
}

torch::Tensor TemporalSelfAttentionImpl::forward(const torch::Tensor& query,
                                                 const torch::Tensor& query_pos,
                                                 const torch::Tensor& prev_bev, int64_t bev_h,
                                                 int64_t bev_w) {
  const auto& o = options_;
  const int64_t B = query.size(0), Q = query.size(1), C = o.embed_dims();
  const int64_t H = o.num_heads(), P = o.num_points();
  TORCH_CHECK(query.dim() == 3 && Q == bev_h * bev_w && query.size(2) == C,
              "TemporalSelfAttention: expected query [B, ", bev_h * bev_w, ", ", C, "], got ",
              query.sizes());
  auto q = query_pos.defined() ? query + query_pos : query;
  auto prev = prev_bev.defined() ? prev_bev : query;
  TORCH_CHECK(prev.sizes() == query.sizes(), "TemporalSelfAttention: expected prev_bev ",
              query.sizes(), ", got ", prev.sizes());
  // Queue 0 = previous, 1 = current; sample-major so batch index = 2b + k.
  auto value = torch::stack({prev, query}, 1).view({B * 2, Q, C});
  auto qcat = torch::cat({prev, q}, -1);  // [B, Q, 2C]
  auto offsets = sampling_offsets(qcat).view({B, Q, H, 2, 1, P, 2});
  auto weights = softmax_last(attention_weights(qcat).view({B, Q, H, 2, P}));
  auto ref = bev_cell_centres(bev_h, bev_w, q.options()).view({1, Q, 1, 1, 1, 1, 2});
  auto wh = torch::tensor({static_cast<double>(bev_w), static_cast<double>(bev_h)}, q.options());
  auto loc = ref + offsets / wh;
  loc = loc.permute({0, 3, 1, 2, 4, 5, 6}).reshape({B * 2, Q, H, 1, P, 2});
  weights = weights.permute({0, 3, 1, 2, 4}).reshape({B * 2, Q, H, 1, P});
  auto shapes = torch::tensor({bev_h, bev_w}, torch::kLong).view({1, 2});
  auto starts = torch::zeros({1}, torch::kLong);
  auto v = value_proj(value).view({B * 2, Q, H, C / H});
  auto out = ops::ms_deform_attn(v, shapes, starts, loc, weights, o.impl());
  out = out.view({B, 2, Q, C}).mean(1);
  return query + drop(out_proj(out));
}

}  // namespace dtcl::models
