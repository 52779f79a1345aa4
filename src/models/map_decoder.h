// The MapTR decoder with its per-layer heads (model.md §4): L decoder layers,
// after layer l a classification branch on the mean of each instance's point
// features and a regression branch per point, points = sigmoid(Δ +
// inverse_sigmoid(r_l)), r_{l+1} = points (detached); the contrastive
// embedding head on the last layer's one-to-one instance features.
//
//   auto dec = MapDecoder(MapDecoderOptions(256, 3));
//   MapDecoderOutput out = dec->forward(query, query_pos, ref0, bev, 200, 100, groups);
#pragma once

#include <torch/torch.h>

#include "models/decoder_layer.h"

namespace dtcl::models {

struct ModelConfig;

struct MapDecoderOptions {
  MapDecoderOptions(int64_t embed_dims, int64_t num_classes)
      : embed_dims_(embed_dims), num_classes_(num_classes) {}
  /// The decoder of `model.decoder` with the model's embed_dims,
  /// num_decoder_layers, num_points_per_line and contrastive_dims, for
  /// `num_classes`.
  static MapDecoderOptions from(const ModelConfig& model, int64_t num_classes);
  TORCH_ARG(int64_t, embed_dims);
  TORCH_ARG(int64_t, num_classes);
  TORCH_ARG(int64_t, num_layers) = 6;
  TORCH_ARG(int64_t, points_per_instance) = 20;
  TORCH_ARG(int64_t, num_heads) = 8;
  TORCH_ARG(int64_t, num_points) = 4;
  TORCH_ARG(int64_t, ffn_dims) = 512;
  TORCH_ARG(double, dropout) = 0.1;
  TORCH_ARG(bool, decoupled) = false;
  /// The self-attention kernel (MapDecoderLayerOptions::attention_impl).
  TORCH_ARG(ops::KernelImpl, attention_impl) = ops::KernelImpl::kAuto;
  /// Contrastive embedding width; 0 = no head.
  TORCH_ARG(int64_t, contrastive_dims) = 256;
};

struct MapDecoderOutput {
  torch::Tensor cls_logits;  ///< [L, B, I, C_cls], all instances (o2o then o2m)
  torch::Tensor points;      ///< [L, B, I, P, 2] normalised
  torch::Tensor embeddings;  ///< [B, I_o2o, D] or undefined
};

class MapDecoderImpl : public torch::nn::Module {
 public:
  explicit MapDecoderImpl(const MapDecoderOptions& options);
  void reset_parameters();
  /// query, query_pos: [B, I·P, C]; reference_points [B, I·P, 2] in (0, 1);
  /// bev [B, H·W, C]; groups.num_o2o instances get the contrastive head.
  MapDecoderOutput forward(const torch::Tensor& query, const torch::Tensor& query_pos,
                           const torch::Tensor& reference_points, const torch::Tensor& bev,
                           int64_t bev_h, int64_t bev_w, const QueryGroups& groups);

  torch::nn::ModuleList layers{nullptr}, cls_branches{nullptr}, reg_branches{nullptr};
  Mlp contrastive_head{nullptr};

 private:
  MapDecoderOptions options_;
};
TORCH_MODULE(MapDecoder);

}  // namespace dtcl::models
