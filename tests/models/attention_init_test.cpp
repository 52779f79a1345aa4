// Pins the random initialisation of the attention modules and of the whole
// tiny model: a content hash of every parameter (names, shapes and float
// bytes, in registration order) after a fixed seed. A change of the order of
// the nn::init calls, or of what they draw, changes the RNG stream and so the
// trained weights of a seeded run; these hashes catch it. The expected values
// were taken from the implementation before the attention init was factored
// into init_deform_attention; a deliberate init change updates them.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <string>

#include "core/hash.h"
#include "data/data_config.h"
#include "model_test_util.h"
#include "models/deformable_attention.h"
#include "models/dtcl_mapper.h"
#include "models/spatial_cross_attention.h"

namespace dtcl::models {
namespace {

std::string parameter_hash(const torch::nn::Module& m) {
  Hasher h;
  for (const auto& p : m.named_parameters()) {
    const auto t = p.value().detach().contiguous().to(torch::kFloat);
    h.update(p.key());
    for (int64_t s : t.sizes()) h.update_pod(s);
    h.update(t.data_ptr<float>(), static_cast<size_t>(t.numel()) * sizeof(float));
  }
  return h.hex();
}

TEST(AttentionInit, MsDeformAttentionIsUnchanged) {
  torch::manual_seed(11);
  MsDeformAttention with_proj(MsDeformAttentionOptions(16).num_heads(4).num_levels(2));
  MsDeformAttention no_proj(
      MsDeformAttentionOptions(16).num_heads(4).num_points(2).output_proj(false));
  EXPECT_EQ(parameter_hash(*with_proj), "caecd18f51997b50");
  EXPECT_EQ(parameter_hash(*no_proj), "c845d8adb7b6a065");
}

TEST(AttentionInit, TemporalSelfAttentionIsUnchanged) {
  torch::manual_seed(12);
  TemporalSelfAttention tsa(TemporalSelfAttentionOptions(16).num_heads(4));
  EXPECT_EQ(parameter_hash(*tsa), "86ac4a3b0779313b");
}

TEST(AttentionInit, SpatialCrossAttentionIsUnchanged) {
  torch::manual_seed(13);
  SpatialCrossAttention gkt(SpatialCrossAttentionOptions(16, 4));
  SpatialCrossAttention deform(SpatialCrossAttentionOptions(16, 4)
                                   .kind(SamplingKind::kDeformable)
                                   .num_heads(4)
                                   .num_levels(2));
  EXPECT_EQ(parameter_hash(*gkt), "4021c39512db2a87");
  EXPECT_EQ(parameter_hash(*deform), "9c1960dcd0b52ea3");
}

// The whole tiny model, GKT and BEVFormer view transformers: every module's
// init in model order.
TEST(AttentionInit, TinyModelIsUnchanged) {
  for (const auto kind : {ViewTransformerKind::kGkt, ViewTransformerKind::kBevFormer}) {
    ModelConfig m = test_util::tiny_model_config();
    m.view_transformer.kind = kind;
    data::DataConfig d;
    d.bev_h = 16;
    d.bev_w = 8;
    d.cameras = {"CAM_FRONT", "CAM_BACK"};
    torch::manual_seed(0);
    auto net = build_model(m, data::model_data_spec(d));
    EXPECT_EQ(parameter_hash(*net),
              kind == ViewTransformerKind::kGkt ? "6029c321fa506a2b" : "2d8385cb8f11fc7e")
        << static_cast<int>(kind);
  }
}

}  // namespace
}  // namespace dtcl::models
