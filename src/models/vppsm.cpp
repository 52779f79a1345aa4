#include "models/vppsm.h"

#include "core/geometry/range2d.h"
#include "models/model_config.h"

namespace dtcl::models {

namespace nn = torch::nn;

namespace {

nn::Sequential instance_head(int64_t in, int64_t hidden, int64_t out) {
  auto seq = conv_bn_relu(in, hidden, 3);
  seq->push_back(nn::Conv2d(nn::Conv2dOptions(hidden, out, 1)));
  return seq;
}

nn::Conv2d identity_1x1(int64_t n) {
  // H_w starts as the identity so that top-k initially selects on Map_inst
  // itself (the map the instance loss supervises) and learns a re-weighting.
  nn::Conv2d c(nn::Conv2dOptions(n, n, 1));
  torch::NoGradGuard ng;
  c->weight.copy_(torch::eye(n).view({n, n, 1, 1}));
  c->bias.zero_();
  return c;
}

torch::Tensor upsample_to(const torch::Tensor& x, int64_t h, int64_t w) {
  return torch::nn::functional::interpolate(x, torch::nn::functional::InterpolateFuncOptions()
                                                   .size(std::vector<int64_t>{h, w})
                                                   .mode(torch::kBilinear)
                                                   .align_corners(true));
}

}  // namespace

VppsmUpImpl::VppsmUpImpl(int64_t in_channels, int64_t out_channels) {
  conv = conv_bn_relu(in_channels, out_channels, 3);
  append_modules(conv, conv_bn_relu(out_channels, out_channels, 3));
  register_module("conv", conv);
}

torch::Tensor VppsmUpImpl::forward(const torch::Tensor& high, const torch::Tensor& low) {
  auto up = upsample_to(low, high.size(2), high.size(3));
  return conv->forward(torch::cat({high, up}, 1));
}

std::pair<torch::Tensor, torch::Tensor> select_top_cells(const torch::Tensor& maps, int64_t k) {
  TORCH_CHECK(maps.dim() == 4, "select_top_cells: expected [B, I, H, W], got ", maps.sizes());
  const int64_t H = maps.size(2), W = maps.size(3);
  TORCH_CHECK(k <= H * W, "select_top_cells: k = ", k, " > ", H * W, " cells");
  auto idx = std::get<1>(maps.detach().flatten(2).topk(k, -1, /*largest=*/true, /*sorted=*/true));
  auto row = torch::div(idx, W, "floor");
  auto col = idx - row * W;
  auto opts = maps.options();
  auto pts = torch::stack({(col.to(opts) + 0.5) / static_cast<double>(W),
                           (row.to(opts) + 0.5) / static_cast<double>(H)},
                          -1);
  return {idx, pts};
}

torch::Tensor principal_axis_order(const torch::Tensor& points, double x_range, double y_range) {
  auto scale = torch::tensor({x_range, y_range}, points.options());
  auto p = points * scale;
  auto c = p - p.mean(2, /*keepdim=*/true);
  auto sxx = (c.select(-1, 0) * c.select(-1, 0)).sum(-1);
  auto syy = (c.select(-1, 1) * c.select(-1, 1)).sum(-1);
  auto sxy = (c.select(-1, 0) * c.select(-1, 1)).sum(-1);
  // Major-axis angle of the 2×2 covariance.
  auto theta = 0.5 * torch::atan2(2.0 * sxy, sxx - syy);
  auto proj =
      c.select(-1, 0) * theta.cos().unsqueeze(-1) + c.select(-1, 1) * theta.sin().unsqueeze(-1);
  return std::get<1>(proj.sort(-1, /*descending=*/false));
}

VppsmImpl::VppsmImpl(const VppsmOptions& o) : options_(o) {
  const int64_t C = o.embed_dims(), w = o.trunk_width();
  trunk = register_module("trunk", ResNet(ResNetOptions(18)
                                              .in_channels(C)
                                              .base_width(w)
                                              .with_maxpool(false)
                                              .num_stages(3)
                                              .out_indices({0, 2})
                                              .zero_init_residual(true)));
  const int64_t up_in = trunk->stage_channels(0) + trunk->stage_channels(2);
  up_inst = register_module("up_inst", VppsmUp(up_in, C));
  up_sem = register_module("up_sem", VppsmUp(up_in, C));
  inst_head = register_module("inst_head", instance_head(C, o.head_channels(), o.num_instances()));
  sem_head = register_module("sem_head", instance_head(C, o.head_channels(), o.num_classes() + 1));
  if (o.num_o2m_instances() > 0) {
    o2m_head =
        register_module("o2m_head", instance_head(C, o.head_channels(), o.num_o2m_instances()));
  }
  if (o.weight_module()) {
    weight = register_module("weight", identity_1x1(o.num_instances()));
    if (o.num_o2m_instances() > 0) {
      o2m_weight = register_module("o2m_weight", identity_1x1(o.num_o2m_instances()));
    }
  }
  if (o.position_encoding()) pos_mlp = register_module("pos_mlp", Mlp(MlpOptions({C, C, C})));
}

VppsmSelection VppsmImpl::select(const torch::Tensor& maps, nn::Conv2d w,
                                 const torch::Tensor& f_pos, const std::vector<double>& pc) {
  const int64_t B = maps.size(0), I = maps.size(1), P = options_.num_points();
  const int64_t C = f_pos.size(1);
  auto scores = w ? w->forward(maps) : maps;
  auto [idx, pts] = select_top_cells(scores, P);
  if (options_.principal_axis_order()) {
    const Range2d range = Range2d::from_pc_range(pc);
    auto perm = principal_axis_order(pts, range.width(), range.height());
    idx = idx.gather(2, perm);
    pts = pts.gather(2, perm.unsqueeze(-1).expand({B, I, P, 2}));
  }
  VppsmSelection s;
  s.scores = scores;
  s.indices = idx;
  s.reference_points = pts.reshape({B, I * P, 2});
  auto flat = idx.reshape({B, 1, I * P}).expand({B, C, I * P});
  auto feat = f_pos.flatten(2).gather(2, flat).transpose(1, 2);  // [B, I·P, C]
  if (pos_mlp) feat = feat + pos_mlp->forward(sine_point_encoding(s.reference_points, C / 2));
  s.query_pos = feat;
  return s;
}

VppsmOutput VppsmImpl::forward(const torch::Tensor& bev, const std::vector<double>& pc_range,
                               bool one_to_many) {
  TORCH_CHECK(bev.dim() == 4 && bev.size(1) == options_.embed_dims(), "Vppsm: expected bev [B, ",
              options_.embed_dims(), ", H, W], got ", bev.sizes());
  TORCH_CHECK(pc_range.size() == 4, "Vppsm: expected pc_range of 4 values");
  const int64_t H = bev.size(2), W = bev.size(3);
  auto feats = trunk->forward(bev);  // x1 [B, w, H/2, W/2], x2 [B, 4w, H/8, W/8]
  VppsmOutput out;
  out.f_pos = upsample_to(up_inst(feats[0], feats[1]), H, W);
  out.instance_maps = inst_head->forward(out.f_pos);
  out.semantic_logits = sem_head->forward(upsample_to(up_sem(feats[0], feats[1]), H, W));
  out.o2o = select(out.instance_maps, weight, out.f_pos, pc_range);
  if (o2m_head && one_to_many) {
    out.o2m_instance_maps = o2m_head->forward(out.f_pos);
    out.o2m = select(out.o2m_instance_maps, o2m_weight, out.f_pos, pc_range);
  }
  return out;
}

VppsmOptions VppsmOptions::from(const ModelConfig& m, int64_t num_classes) {
  const VppsmConfig& v = m.vppsm;
  return VppsmOptions(m.embed_dims, m.num_queries, m.num_points_per_line, num_classes)
      .num_o2m_instances(m.hybrid.num_queries)
      .trunk_width(v.trunk_width)
      .head_channels(v.head_channels)
      .position_encoding(v.position_encoding)
      .weight_module(v.weight_module)
      .principal_axis_order(v.point_order == PointOrder::kPrincipalAxis);
}

}  // namespace dtcl::models
