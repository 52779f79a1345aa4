#include "models/bev_former_encoder.h"

#include "data/model_data_spec.h"
#include "models/model_config.h"

namespace dtcl::models {

namespace nn = torch::nn;

BevFormerLayerImpl::BevFormerLayerImpl(const BevFormerEncoderOptions& o)
    : bev_h_(o.bev_h()), bev_w_(o.bev_w()) {
  const int64_t C = o.embed_dims();
  self_attn = register_module("self_attn", TemporalSelfAttention(TemporalSelfAttentionOptions(C)
                                                                     .num_heads(o.tsa_heads())
                                                                     .num_points(o.tsa_points())
                                                                     .dropout(o.dropout())));
  cross_attn = register_module(
      "cross_attn", SpatialCrossAttention(SpatialCrossAttentionOptions(C, o.num_points_in_pillar())
                                              .kind(o.sampling())
                                              .num_levels(o.num_levels())
                                              .kernel_h(o.kernel_h())
                                              .kernel_w(o.kernel_w())
                                              .num_heads(o.deform_heads())
                                              .num_points(o.deform_points())
                                              .dropout(o.dropout())));
  ffn = register_module("ffn", Ffn(FfnOptions(C, o.ffn_dims()).dropout(o.dropout())));
  norm1 = register_module("norm1", nn::LayerNorm(nn::LayerNormOptions({C})));
  norm2 = register_module("norm2", nn::LayerNorm(nn::LayerNormOptions({C})));
  norm3 = register_module("norm3", nn::LayerNorm(nn::LayerNormOptions({C})));
}

torch::Tensor BevFormerLayerImpl::forward(const torch::Tensor& query, const torch::Tensor& bev_pos,
                                          const torch::Tensor& value, const torch::Tensor& shapes,
                                          const torch::Tensor& starts,
                                          const PillarProjection& proj) {
  auto x = norm1(self_attn(query, bev_pos, torch::Tensor(), bev_h_, bev_w_));
  x = norm2(cross_attn(x, value, shapes, starts, proj));
  return norm3(ffn(x));
}

BevFormerEncoderImpl::BevFormerEncoderImpl(const BevFormerEncoderOptions& o) : options_(o) {
  TORCH_CHECK(o.pc_range().size() == 4, "BevFormerEncoder: expected pc_range of 4 values");
  const int64_t C = o.embed_dims();
  bev_embedding = register_module("bev_embedding", nn::Embedding(o.bev_h() * o.bev_w(), C));
  positional_encoding = register_module("positional_encoding",
                                        LearnedPositionalEncoding(C / 2, o.bev_h(), o.bev_w()));
  if (o.use_can_bus()) {
    can_bus_mlp = register_module("can_bus_mlp", Mlp(MlpOptions({18, C / 2, C}).final_relu(true)));
    can_bus_norm = register_module("can_bus_norm", nn::LayerNorm(nn::LayerNormOptions({C})));
  }
  cams_embeds = register_parameter("cams_embeds", torch::empty({o.num_cams(), C}));
  level_embeds = register_parameter("level_embeds", torch::empty({o.num_levels(), C}));
  layers = register_module("layers", nn::ModuleList());
  for (int64_t i = 0; i < o.num_layers(); ++i) layers->push_back(BevFormerLayer(o));
  reset_parameters();
}

void BevFormerEncoderImpl::reset_parameters() {
  // model.md §3.2: xavier on every ≥ 2-D parameter, then the deformable
  // attentions re-run their own init; level / camera embeddings ~ N(0, 1).
  xavier_init_all(*this);
  for (auto& m : modules(false)) {
    if (auto* tsa = m->as<TemporalSelfAttentionImpl>()) tsa->reset_parameters();
    if (auto* sca = m->as<SpatialCrossAttentionImpl>()) sca->reset_parameters();
  }
  torch::NoGradGuard ng;
  nn::init::normal_(cams_embeds);
  nn::init::normal_(level_embeds);
  // The BEV queries and the positional encoding live in MapTR's head, outside
  // the xavier pass: Embedding's N(0, 1) and the encoding's U(0, 1).
  nn::init::normal_(bev_embedding->weight);
  nn::init::uniform_(positional_encoding->row_embed->weight);
  nn::init::uniform_(positional_encoding->col_embed->weight);
}

torch::Tensor BevFormerEncoderImpl::forward(const std::vector<torch::Tensor>& feats,
                                            const torch::Tensor& model2img, int64_t img_h,
                                            int64_t img_w, const torch::Tensor& can_bus) {
  const auto& o = options_;
  TORCH_CHECK(static_cast<int64_t>(feats.size()) == o.num_levels(), "BevFormerEncoder: expected ",
              o.num_levels(), " feature levels, got ", feats.size());
  const int64_t B = feats[0].size(0), N = feats[0].size(1), C = o.embed_dims();
  TORCH_CHECK(N <= o.num_cams(), "BevFormerEncoder: ", N, " cameras but only ", o.num_cams(),
              " camera embeddings (data.cameras)");
  // Camera tokens: [B·N, S, C] with camera and level embeddings added.
  std::vector<torch::Tensor> tokens;
  std::vector<int64_t> shape_vals, starts_vals;
  int64_t start = 0;
  for (int64_t l = 0; l < o.num_levels(); ++l) {
    const auto& f = feats[l];
    TORCH_CHECK(f.dim() == 5 && f.size(0) == B && f.size(1) == N && f.size(2) == C,
                "BevFormerEncoder: expected level ", l, " [", B, ", ", N, ", ", C, ", h, w], got ",
                f.sizes());
    auto t = f.flatten(3).permute({0, 1, 3, 2});  // [B, N, hw, C]
    t = t + cams_embeds.narrow(0, 0, N).view({1, N, 1, C}) + level_embeds[l].view({1, 1, 1, C});
    tokens.push_back(t);
    shape_vals.insert(shape_vals.end(), {f.size(3), f.size(4)});
    starts_vals.push_back(start);
    start += f.size(3) * f.size(4);
  }
  auto value = torch::cat(tokens, 2).reshape({B * N, start, C});
  auto shapes = torch::tensor(shape_vals, torch::kLong).view({o.num_levels(), 2});
  auto starts = torch::tensor(starts_vals, torch::kLong);

  auto query = bev_embedding->weight.unsqueeze(0).expand({B, -1, -1});
  if (o.use_can_bus()) {
    TORCH_CHECK(
        can_bus.defined() && can_bus.dim() == 2 && can_bus.size(0) == B && can_bus.size(1) == 18,
        "BevFormerEncoder: expected can_bus [", B, ", 18], got ",
        can_bus.defined() ? can_bus.sizes() : c10::IntArrayRef{});
    query = query + can_bus_norm(can_bus_mlp(can_bus.to(query.options()))).unsqueeze(1);
  }
  auto pos = positional_encoding->forward().unsqueeze(0).expand({B, -1, -1});
  auto anchors = pillar_anchors(o.bev_h(), o.bev_w(), o.num_points_in_pillar(), o.pc_range(),
                                o.z_range(), query.options());
  auto proj = project_pillars(anchors, model2img, img_h, img_w);
  auto x = query;
  for (const auto& layer : *layers) {
    x = layer->as<BevFormerLayerImpl>()->forward(x, pos, value, shapes, starts, proj);
  }
  return x;
}

namespace {

// The settings GKT and BEVFormer share (BevEncoderConfig).
BevFormerEncoderOptions encoder_options(const BevEncoderConfig& e, int64_t embed_dims,
                                        int64_t num_levels, const data::ModelDataSpec& data) {
  return BevFormerEncoderOptions(embed_dims, data.bev_h, data.bev_w, data.pc_range)
      .z_range(e.z_range)
      .num_layers(e.num_layers)
      .num_points_in_pillar(e.num_points_in_pillar)
      .num_levels(num_levels)
      .num_cams(data.num_cams)
      .ffn_dims(e.ffn_dims)
      .dropout(e.dropout)
      .use_can_bus(e.use_can_bus)
      .tsa_heads(e.tsa_heads)
      .tsa_points(e.tsa_points);
}

}  // namespace

BevFormerEncoderOptions BevFormerEncoderOptions::from(const GktConfig& g, int64_t embed_dims,
                                                      int64_t num_levels,
                                                      const data::ModelDataSpec& data) {
  return encoder_options(g, embed_dims, num_levels, data)
      .sampling(SamplingKind::kGkt)
      .kernel_h(g.kernel[0])
      .kernel_w(g.kernel[1]);
}

BevFormerEncoderOptions BevFormerEncoderOptions::from(const BevFormerConfig& b, int64_t embed_dims,
                                                      int64_t num_levels,
                                                      const data::ModelDataSpec& data) {
  return encoder_options(b, embed_dims, num_levels, data)
      .sampling(SamplingKind::kDeformable)
      .deform_heads(b.deform_heads)
      .deform_points(b.deform_points);
}

}  // namespace dtcl::models
