// Synthetic camera rigs and frames for the model tests.
#pragma once

#include "models/model_config.h"
#include "models/synthetic_frame.h"

namespace dtcl::models::test_util {

inline data::FrameBatch make_frame(int64_t B, int64_t N, int64_t img_h, int64_t img_w) {
  return make_synthetic_frame(B, N, img_h, img_w);
}

/// A DTCLMapper small enough for unit tests: ResNet-18 of width 8, 16
/// channels, 4 queries of 5 points, 2 decoder layers, VPPSM and 6 hybrid queries.
inline ModelConfig tiny_model_config() {
  ModelConfig m;
  m.embed_dims = 16;
  m.num_queries = 4;
  m.num_points_per_line = 5;
  m.num_decoder_layers = 2;
  m.contrastive_dims = 8;
  m.backbone.depth = 18;
  m.backbone.base_width = 8;
  m.view_transformer.gkt.ffn_dims = 32;
  m.view_transformer.gkt.tsa_heads = 4;
  m.view_transformer.bevformer.ffn_dims = 32;
  m.view_transformer.bevformer.tsa_heads = 4;
  m.view_transformer.bevformer.deform_heads = 4;
  m.view_transformer.lss.dbound = {1.0, 9.0, 2.0};
  m.view_transformer.lss.aspp_mid = 8;
  m.fusion.num_heads = 4;
  m.decoder.num_heads = 4;
  m.decoder.num_points = 2;
  m.decoder.ffn_dims = 32;
  m.vppsm.trunk_width = 8;
  m.vppsm.head_channels = 8;
  m.hybrid.num_queries = 6;
  return m;
}

}  // namespace dtcl::models::test_util
