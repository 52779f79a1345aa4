// The whole model on tiny configs (every view transformer and switch), one
// forward of the real DTCLMapper-b shape, and decoding.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"
#include "data/data_config.h"
#include "model_test_util.h"
#include "models/dtcl_mapper.h"
#include "test_paths.h"

namespace dtcl::models {
namespace {

using Sizes = std::vector<int64_t>;

ModelConfig tiny_config() { return test_util::tiny_model_config(); }

void check_model(const ModelConfig& m) {
  torch::manual_seed(0);
  data::DataConfig d;
  d.bev_h = 16;
  d.bev_w = 8;
  d.cameras = {"CAM_FRONT", "CAM_BACK"};
  m.validate(config::Key("model"));
  auto net = build_model(m, data::model_data_spec(d));
  net->train();
  auto frame = test_util::make_frame(2, 2, 64, 96);
  ForwardOptions fo;
  if (m.fusion.kind != TemporalFusionKind::kNone) {
    fo.prev_bev = torch::randn({2, 16, 16, 8});
    fo.prev2current = torch::eye(3).unsqueeze(0).repeat({2, 1, 1});
  }
  auto p = net->forward(frame, fo);
  const int64_t L = 2, Q = 4, P = 5;
  EXPECT_EQ(p.cls_logits.sizes(), (Sizes{L, 2, Q, 3}));
  EXPECT_EQ(p.points.sizes(), (Sizes{L, 2, Q, P, 2}));
  EXPECT_EQ(p.bev.sizes(), (Sizes{2, 16, 16, 8}));
  EXPECT_EQ(p.embeddings.sizes(), (Sizes{2, Q, 8}));
  if (m.hybrid.num_queries > 0) {
    EXPECT_EQ(p.o2m_cls_logits.sizes(), (Sizes{L, 2, 6, 3}));
    EXPECT_EQ(p.o2m_points.sizes(), (Sizes{L, 2, 6, P, 2}));
  } else {
    EXPECT_FALSE(p.o2m_cls_logits.defined());
  }
  if (m.vppsm.enabled) {
    EXPECT_EQ(p.instance_maps.sizes(), (Sizes{2, Q, 16, 8}));
    EXPECT_EQ(p.semantic_logits.sizes(), (Sizes{2, 4, 16, 8}));
  } else {
    EXPECT_FALSE(p.instance_maps.defined());
  }
  EXPECT_EQ(p.depth.defined(), m.view_transformer.kind == ViewTransformerKind::kLss);
  // Gradients reach the trainable backbone stages through every path.
  auto loss = p.cls_logits.sum() + p.points.sum() + p.embeddings.sum();
  if (p.instance_maps.defined()) loss = loss + p.instance_maps.mean();
  loss.backward();
  auto g = net->backbone->layers[3]->parameters()[0].grad();
  ASSERT_TRUE(g.defined());
  EXPECT_GT(g.abs().sum().item<double>(), 0.0);
  // Eval: no one-to-many queries.
  net->eval();
  torch::NoGradGuard ng;
  auto e = net->forward(frame, fo);
  EXPECT_FALSE(e.o2m_points.defined());
}

TEST(DTCLMapper, TinyGkt) { check_model(tiny_config()); }

TEST(DTCLMapper, TinyBevFormerDecoupledGru) {
  auto m = tiny_config();
  m.view_transformer.kind = ViewTransformerKind::kBevFormer;
  m.decoder.decoupled_self_attention = true;
  m.fusion.kind = TemporalFusionKind::kGru;
  m.vppsm.point_order = PointOrder::kScore;
  check_model(m);
}

TEST(DTCLMapper, TinyLssSelfAttentionFusion) {
  auto m = tiny_config();
  m.view_transformer.kind = ViewTransformerKind::kLss;
  m.fusion.kind = TemporalFusionKind::kSelfAttention;
  check_model(m);
}

TEST(DTCLMapper, TinyMaptrBaseline) {
  auto m = tiny_config();
  m.vppsm.enabled = false;
  m.hybrid.num_queries = 0;
  check_model(m);
}

TEST(DTCLMapper, ConfigErrorsNameTheKey) {
  auto m = tiny_config();
  m.fpn_out_levels = 2;
  m.backbone.out_indices = {2, 3};
  DTCL_EXPECT_THROW_WITH(config::Validator::run(m, config::Key("model")),
                         "model.fpn_out_levels: gkt and lss use one feature level, got 2");
  m = tiny_config();
  m.view_transformer.kind = ViewTransformerKind::kBevFormer;
  m.view_transformer.bevformer.deform_points = 6;
  m.view_transformer.bevformer.num_points_in_pillar = 4;
  DTCL_EXPECT_THROW_WITH(config::Validator::run(m, config::Key("model")),
                         "model.view_transformer.bevformer.deform_points: must be a multiple of "
                         "num_points_in_pillar (4), got 6");
  // Only the chosen kind is validated: the same bevformer values pass with gkt.
  m.view_transformer.kind = ViewTransformerKind::kGkt;
  EXPECT_NO_THROW(config::Validator::run(m, config::Key("model")));
}

TEST(DTCLMapper, DecodeTopScoresToMetres) {
  MapPredictions p;
  p.cls_logits = torch::full({1, 1, 3, 2}, -10.0);
  p.cls_logits[0][0][2][1] = 2.0;  // best: query 2, class 1
  p.cls_logits[0][0][0][0] = 1.0;  // second: query 0, class 0
  p.points = torch::zeros({1, 1, 3, 2, 2});
  p.points[0][0][2][1] = torch::tensor({1.0, 0.25});
  auto out = decode_predictions(p, {-15, -30, 15, 30}, 4);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].size(), 4u);
  EXPECT_EQ(out[0][0].label, 1);
  EXPECT_NEAR(out[0][0].score, 1.0 / (1.0 + std::exp(-2.0)), 1e-6);
  ASSERT_EQ(out[0][0].points.size(), 2u);
  EXPECT_DOUBLE_EQ(out[0][0].points[0].x, -15.0);
  EXPECT_DOUBLE_EQ(out[0][0].points[1].x, 15.0);
  EXPECT_DOUBLE_EQ(out[0][0].points[1].y, -15.0);
  EXPECT_EQ(out[0][1].label, 0);
  EXPECT_GT(out[0][1].score, out[0][2].score);
}

// The real DTCLMapper-b shapes (R50, 6 × 480 × 800, BEV 200 × 100, 50 × 20
// queries, 6 layers): one inference forward at batch 1.
TEST(DTCLMapper, RealDtclBShapes) {
  ModelConfig m;  // defaults are DTCLMapper-b on nuScenes
  data::DataConfig d;
  m.validate(config::Key("model"));
  torch::manual_seed(0);
  auto net = build_model(m, data::model_data_spec(d));
  net->eval();
  torch::NoGradGuard ng;
  auto frame = test_util::make_frame(1, 6, 480, 800);
  auto p = net->forward(frame, {});
  EXPECT_EQ(p.cls_logits.sizes(), (Sizes{6, 1, 50, 3}));
  EXPECT_EQ(p.points.sizes(), (Sizes{6, 1, 50, 20, 2}));
  EXPECT_EQ(p.instance_maps.sizes(), (Sizes{1, 50, 200, 100}));
  EXPECT_EQ(p.bev.sizes(), (Sizes{1, 256, 200, 100}));
  EXPECT_TRUE(torch::isfinite(p.points).all().item<bool>());
}

}  // namespace
}  // namespace dtcl::models
