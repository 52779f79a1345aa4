#include "models/temporal_fusion.h"

#include "core/geometry/range_tensor.h"
#include "data/model_data_spec.h"
#include "models/model_config.h"

namespace dtcl::models {

namespace nn = torch::nn;

torch::Tensor align_bev(const torch::Tensor& prev, const torch::Tensor& prev2cur,
                        const std::vector<double>& pc) {
  TORCH_CHECK(prev.dim() == 4, "align_bev: expected prev [B, C, H, W], got ", prev.sizes());
  TORCH_CHECK(prev2cur.dim() == 3 && prev2cur.size(1) == 3 && prev2cur.size(2) == 3,
              "align_bev: expected prev2cur [B, 3, 3], got ", prev2cur.sizes());
  const int64_t B = prev.size(0), H = prev.size(2), W = prev.size(3);
  auto o = prev.options();
  auto c = bev_cell_centres(H, W, o);  // [HW, 2] normalised
  const Range2d range = Range2d::from_pc_range(pc);
  const auto m = denormalize_points(c, range);  // [HW, 2] metres
  auto hom =
      torch::stack({m.select(1, 0), m.select(1, 1), torch::ones({m.size(0)}, o)}, 0);  // [3, HW]
  auto cur2prev = torch::inverse(prev2cur.to(o));
  auto p = torch::matmul(cur2prev, hom.unsqueeze(0));  // [B, 3, HW]
  // grid_sample coordinates in [-1, 1] (align_corners = false).
  const auto uv = normalize_points(p.narrow(1, 0, 2).transpose(1, 2), range);  // [B, HW, 2]
  auto grid = (uv * 2.0 - 1.0).reshape({B, H, W, 2});
  return nn::functional::grid_sample(prev, grid,
                                     nn::functional::GridSampleFuncOptions()
                                         .mode(torch::kBilinear)
                                         .padding_mode(torch::kZeros)
                                         .align_corners(false));
}

TemporalFusionImpl::TemporalFusionImpl(const TemporalFusionOptions& o) : options_(o) {
  const int64_t C = o.embed_dims();
  if (o.gru()) {
    gates = register_module("gates", Conv2d(nn::Conv2dOptions(2 * C, 2 * C, 3).padding(1)));
    candidate = register_module("candidate", Conv2d(nn::Conv2dOptions(2 * C, C, 3).padding(1)));
  } else {
    attn = register_module("attn", TemporalSelfAttention(TemporalSelfAttentionOptions(C)
                                                             .num_heads(o.num_heads())
                                                             .num_points(o.num_points())
                                                             .dropout(o.dropout())));
    norm = register_module("norm", nn::LayerNorm(nn::LayerNormOptions({C})));
  }
}

torch::Tensor TemporalFusionImpl::forward(const torch::Tensor& cur, const torch::Tensor& prev,
                                          const torch::Tensor& prev2cur) {
  const auto& o = options_;
  TORCH_CHECK(cur.dim() == 4 && cur.size(1) == o.embed_dims() && cur.size(2) == o.bev_h() &&
                  cur.size(3) == o.bev_w(),
              "TemporalFusion: expected cur [B, ", o.embed_dims(), ", ", o.bev_h(), ", ", o.bev_w(),
              "], got ", cur.sizes());
  auto aligned = prev.defined() ? align_bev(prev, prev2cur, o.pc_range()) : cur;
  if (o.gru()) {
    // ConvGRU with the aligned history as hidden state and the current BEV as input.
    auto zr = torch::sigmoid(gates(torch::cat({cur, aligned}, 1))).chunk(2, 1);
    auto n = torch::tanh(candidate(torch::cat({cur, zr[1] * aligned}, 1)));
    return (1 - zr[0]) * n + zr[0] * aligned;
  }
  auto q = cur.flatten(2).transpose(1, 2);
  auto pv = aligned.flatten(2).transpose(1, 2);
  auto out = norm(attn(q, torch::Tensor(), pv, o.bev_h(), o.bev_w()));
  return out.transpose(1, 2).reshape(cur.sizes());
}

TemporalFusionOptions TemporalFusionOptions::from(const FusionConfig& f, int64_t embed_dims,
                                                  const data::ModelDataSpec& data) {
  return TemporalFusionOptions(embed_dims, data.bev_h, data.bev_w, data.pc_range)
      .gru(f.kind == TemporalFusionKind::kGru)
      .num_heads(f.num_heads)
      .num_points(f.num_points)
      .dropout(f.dropout);
}

}  // namespace dtcl::models
