#include "models/map_decoder.h"

#include <cmath>

#include "models/blocks.h"
#include "models/model_config.h"

namespace dtcl::models {

namespace nn = torch::nn;

MapDecoderImpl::MapDecoderImpl(const MapDecoderOptions& o) : options_(o) {
  const int64_t C = o.embed_dims();
  layers = register_module("layers", nn::ModuleList());
  cls_branches = register_module("cls_branches", nn::ModuleList());
  reg_branches = register_module("reg_branches", nn::ModuleList());
  for (int64_t l = 0; l < o.num_layers(); ++l) {
    layers->push_back(MapDecoderLayer(MapDecoderLayerOptions(C)
                                          .num_heads(o.num_heads())
                                          .num_points(o.num_points())
                                          .ffn_dims(o.ffn_dims())
                                          .dropout(o.dropout())
                                          .decoupled(o.decoupled())
                                          .attention_impl(o.attention_impl())
                                          .points_per_instance(o.points_per_instance())));
    cls_branches->push_back(Mlp(MlpOptions({C, C, C, o.num_classes()}).layer_norm(true)));
    reg_branches->push_back(Mlp(MlpOptions({C, C, C, 2})));
  }
  if (o.contrastive_dims() > 0) {
    contrastive_head =
        register_module("contrastive_head", Mlp(MlpOptions({C, C, C, o.contrastive_dims()})));
  }
  reset_parameters();
}

void MapDecoderImpl::reset_parameters() {
  xavier_init_all(*layers);
  torch::NoGradGuard ng;
  for (auto& m : layers->modules(false)) {
    if (auto* a = m->as<MsDeformAttentionImpl>()) a->reset_parameters();
  }
  // Focal-loss prior 0.01 on the final classification bias.
  const double bias = -std::log((1.0 - 0.01) / 0.01);
  for (const auto& b : *cls_branches) nn::init::constant_(b->as<MlpImpl>()->last->bias, bias);
}

MapDecoderOutput MapDecoderImpl::forward(const torch::Tensor& query, const torch::Tensor& query_pos,
                                         const torch::Tensor& reference_points,
                                         const torch::Tensor& bev, int64_t bev_h, int64_t bev_w,
                                         const QueryGroups& groups) {
  const auto& o = options_;
  const int64_t B = query.size(0), T = query.size(1), P = o.points_per_instance(), I = T / P;
  TORCH_CHECK(I * P == T, "MapDecoder: ", T, " queries are not instances of ", P, " points");
  TORCH_CHECK(reference_points.sizes() == torch::IntArrayRef({B, T, 2}),
              "MapDecoder: expected reference_points [", B, ", ", T, ", 2], got ",
              reference_points.sizes());
  TORCH_CHECK(bev.dim() == 3 && bev.size(1) == bev_h * bev_w, "MapDecoder: expected bev [B, ",
              bev_h * bev_w, ", C], got ", bev.sizes());
  auto shapes = torch::tensor({bev_h, bev_w}, torch::kLong).view({1, 2});
  auto starts = torch::zeros({1}, torch::kLong);
  std::vector<torch::Tensor> cls, pts;
  auto x = query;
  auto ref = reference_points;
  for (size_t l = 0; l < layers->size(); ++l) {
    x = layers[l]->as<MapDecoderLayerImpl>()->forward(x, query_pos, ref, bev, shapes, starts,
                                                      groups);
    auto inst = x.view({B, I, P, -1}).mean(2);
    cls.push_back(cls_branches[l]->as<MlpImpl>()->forward(inst));
    auto delta = reg_branches[l]->as<MlpImpl>()->forward(x);
    auto p = torch::sigmoid(delta + inverse_sigmoid(ref));
    pts.push_back(p.view({B, I, P, 2}));
    ref = p.detach();
  }
  MapDecoderOutput out;
  out.cls_logits = torch::stack(cls);
  out.points = torch::stack(pts);
  if (contrastive_head) {
    const int64_t n = groups.num_o2o > 0 ? groups.num_o2o : I;
    auto inst = x.view({B, I, P, -1}).narrow(1, 0, n).mean(2);
    out.embeddings = contrastive_head->forward(inst);
  }
  return out;
}

MapDecoderOptions MapDecoderOptions::from(const ModelConfig& m, int64_t num_classes) {
  const DecoderConfig& d = m.decoder;
  return MapDecoderOptions(m.embed_dims, num_classes)
      .num_layers(m.num_decoder_layers)
      .points_per_instance(m.num_points_per_line)
      .num_heads(d.num_heads)
      .num_points(d.num_points)
      .ffn_dims(d.ffn_dims)
      .dropout(d.dropout)
      .decoupled(d.decoupled_self_attention)
      .attention_impl(d.memory_efficient_attention ? ops::KernelImpl::kAuto
                                                   : ops::KernelImpl::kReference)
      .contrastive_dims(m.contrastive_dims);
}

}  // namespace dtcl::models
