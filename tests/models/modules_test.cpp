// Module-level tests on tiny shapes: hand-derived values, invariances and
// gradients of every building block of the DTCLMapper model tree.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "model_test_util.h"
#include "models/bev_former_encoder.h"
#include "models/blocks.h"
#include "models/decoder_layer.h"
#include "models/deformable_attention.h"
#include "models/lss.h"
#include "models/map_decoder.h"
#include "models/spatial_cross_attention.h"
#include "models/temporal_fusion.h"
#include "models/vppsm.h"
#include "ops/gkt_sample.h"
#include "ops/linear.h"
#include "ops/ms_deform_attn.h"

namespace dtcl::models {
namespace {

using Sizes = std::vector<int64_t>;

TEST(Blocks, InverseSigmoidAndSineEncoding) {
  auto x = torch::tensor({-3.0, 0.0, 2.5}, torch::kDouble);
  EXPECT_TRUE(torch::allclose(inverse_sigmoid(torch::sigmoid(x)), x, 1e-9, 1e-9));
  // Clamped: 0 → log(1e-5 / 1).
  EXPECT_NEAR(inverse_sigmoid(torch::zeros({1}, torch::kDouble)).item<double>(), std::log(1e-5),
              1e-12);
  auto e = sine_point_encoding(torch::tensor({{0.25, 0.5}}, torch::kDouble), 4);
  ASSERT_EQ(e.sizes(), (Sizes{1, 8}));
  // enc(v = 0.5) first: i = 0 → sin(π), i = 1 → cos(π), i = 2 → sin(π/100).
  EXPECT_NEAR(e[0][0].item<double>(), 0.0, 1e-12);
  EXPECT_NEAR(e[0][1].item<double>(), -1.0, 1e-12);
  EXPECT_NEAR(e[0][2].item<double>(), std::sin(M_PI / 100.0), 1e-12);
  // enc(u = 0.25): i = 0 → sin(π/2).
  EXPECT_NEAR(e[0][4].item<double>(), 1.0, 1e-12);
}

// The short-row softmax is torch::softmax: values and gradients for the
// attention-weight shapes (rows of 4, 15), a long row, a vector and no rows.
TEST(Blocks, SoftmaxLastEqualsTorchSoftmax) {
  torch::manual_seed(5);
  for (const std::vector<int64_t>& shape : std::vector<std::vector<int64_t>>{
           {3, 50, 8, 2, 4}, {2, 70, 4, 1, 15}, {5, 40}, {7}, {0, 4}}) {
    auto x = (torch::randn(shape) * 3).requires_grad_();
    auto y = softmax_last(x);
    auto r = torch::softmax(x, -1);
    ASSERT_EQ(y.sizes(), r.sizes());
    if (x.numel() == 0) continue;
    EXPECT_LT((y - r).abs().max().item<float>(), 1e-6) << x.sizes();
    const auto g = torch::randn(shape);
    const auto gy = torch::autograd::grad({y}, {x}, {g})[0];
    const auto gr = torch::autograd::grad({r}, {x}, {g})[0];
    EXPECT_LT((gy - gr).abs().max().item<float>(), 1e-5) << x.sizes();
  }
}

TEST(DeformableAttention, OffsetBiasCircle) {
  auto b = deform_offset_bias_init(4, 1, 2).view({4, 1, 2, 2});
  // Head 0 along +x, head 1 along +y (angle π/2), point p scaled by p + 1.
  EXPECT_NEAR(b[0][0][0][0].item<float>(), 1.0f, 1e-6);
  EXPECT_NEAR(b[0][0][1][0].item<float>(), 2.0f, 1e-6);
  EXPECT_NEAR(b[1][0][1][1].item<float>(), 2.0f, 1e-6);
  EXPECT_NEAR(b[1][0][1][0].item<float>(), 0.0f, 1e-6);
  EXPECT_NEAR(b[2][0][0][0].item<float>(), -1.0f, 1e-6);
  auto c = bev_cell_centres(2, 4, torch::TensorOptions());
  EXPECT_TRUE(torch::allclose(c[5], torch::tensor({0.375f, 0.75f})));
}

TEST(DeformableAttention, DecoderAttentionShapesAndGradients) {
  MsDeformAttention attn(MsDeformAttentionOptions(16).num_heads(4).num_points(2).dropout(0.0));
  auto q = torch::randn({2, 5, 16}, torch::requires_grad());
  auto v = torch::randn({2, 6 * 4, 16}, torch::requires_grad());
  auto ref = torch::rand({2, 5, 2});
  auto out = attn(q, torch::Tensor(), ref, v, torch::tensor({6, 4}, torch::kLong).view({1, 2}),
                  torch::zeros({1}, torch::kLong));
  ASSERT_EQ(out.sizes(), (Sizes{2, 5, 16}));
  out.sum().backward();
  EXPECT_GT(v.grad().abs().sum().item<double>(), 0.0);
  EXPECT_GT(attn->sampling_offsets->weight.grad().abs().sum().item<double>(), 0.0);
}

TEST(DeformableAttention, TemporalSelfAttention) {
  TemporalSelfAttention tsa(TemporalSelfAttentionOptions(16).num_heads(4).num_points(2).dropout(0));
  auto q = torch::randn({2, 12, 16});
  auto out = tsa(q, torch::randn({2, 12, 16}), torch::Tensor(), 3, 4);
  ASSERT_EQ(out.sizes(), (Sizes{2, 12, 16}));
  // A different previous BEV changes the result.
  auto out2 = tsa(q, torch::Tensor(), torch::randn({2, 12, 16}), 3, 4);
  auto out3 = tsa(q, torch::Tensor(), torch::Tensor(), 3, 4);
  EXPECT_FALSE(torch::allclose(out2, out3));
}

TEST(SpatialCrossAttention, ProjectionOfAKnownPoint) {
  auto f = test_util::make_frame(1, 2, 32, 48);
  // 10 m straight ahead at camera height: image centre of camera 0.
  auto anchors = torch::tensor({{{0.0f, 10.0f, 1.5f}}});
  auto proj = project_pillars(anchors, f.model2img, 32, 48);
  EXPECT_NEAR(proj.uv[0][0][0][0][0].item<float>(), 0.5f, 1e-5);
  EXPECT_NEAR(proj.uv[0][0][0][0][1].item<float>(), 0.5f, 1e-5);
  EXPECT_TRUE(proj.hit[0][0][0].item<bool>());
  EXPECT_FALSE(proj.hit[0][1][0].item<bool>());  // the rear camera
  auto a = pillar_anchors(2, 4, 2, {-15, -30, 15, 30}, {-2, 2}, torch::TensorOptions());
  ASSERT_EQ(a.sizes(), (Sizes{8, 2, 3}));
  EXPECT_TRUE(torch::allclose(a[5][1], torch::tensor({-3.75f, 15.0f, 1.0f})));
}

void check_sca(SamplingKind kind) {
  auto f = test_util::make_frame(1, 2, 32, 48);
  SpatialCrossAttention sca(
      SpatialCrossAttentionOptions(16, 2).kind(kind).num_heads(4).num_points(4).dropout(0.0));
  auto anchors = pillar_anchors(4, 2, 2, {-15, -30, 15, 30}, {-2, 2}, torch::TensorOptions());
  auto proj = project_pillars(anchors, f.model2img, 32, 48);
  // Force one query to hit no camera: its output must equal its input.
  proj.hit.select(2, 3).fill_(false);
  auto q = torch::randn({1, 8, 16});
  auto value = torch::randn({2, 4 * 6, 16}, torch::requires_grad());
  auto out = sca(q, value, torch::tensor({4, 6}, torch::kLong).view({1, 2}),
                 torch::zeros({1}, torch::kLong), proj);
  ASSERT_EQ(out.sizes(), (Sizes{1, 8, 16}));
  EXPECT_TRUE(torch::equal(out[0][3], q[0][3]));
  out.sum().backward();
  EXPECT_GT(value.grad().abs().sum().item<double>(), 0.0);
}

TEST(SpatialCrossAttention, GktMissingCamerasKeepTheResidual) { check_sca(SamplingKind::kGkt); }
TEST(SpatialCrossAttention, DeformableMissingCamerasKeepTheResidual) {
  check_sca(SamplingKind::kDeformable);
}

// Each camera attends only with the queries it sees (MapTR's rebatching):
// the output equals the dense formula that samples every query in every
// camera and masks the misses, for random hit patterns of two samples.
void check_sca_matches_dense(SamplingKind kind) {
  torch::manual_seed(7);
  const int64_t B = 2, N = 3, C = 16, Z = 2, Q = 12, H = 4, P = 4;
  auto f = test_util::make_frame(B, N, 32, 48);
  SpatialCrossAttention sca(
      SpatialCrossAttentionOptions(C, Z).kind(kind).num_heads(H).num_points(P).dropout(0.0));
  auto anchors = pillar_anchors(4, 3, Z, {-15, -30, 15, 30}, {-2, 2}, torch::TensorOptions());
  auto proj = project_pillars(anchors, f.model2img, 32, 48);
  proj.uv = torch::rand({B, N, Q, Z, 2});
  proj.hit = torch::rand({B, N, Q}) > 0.5;
  proj.hit[1].fill_(false);  // the second sample sees nothing: its output is its input
  const auto shapes = torch::tensor({4, 6}, torch::kLong).view({1, 2});
  const auto starts = torch::zeros({1}, torch::kLong);
  auto q = torch::randn({B, Q, C});
  auto value = torch::randn({B * N, 4 * 6, C});
  auto out = sca(q, value, shapes, starts, proj);
  torch::Tensor dense;
  if (kind == SamplingKind::kGkt) {
    auto v = sca->value_proj(value).reshape({B * N, 24, Z, C / Z});
    auto w = torch::softmax(sca->attention_weights(q).reshape({B, 1, Q, Z, 1, 15}), -1)
                 .expand({B, N, Q, Z, 1, 15})
                 .reshape({B * N, Q, Z, 1, 15});
    dense = ops::gkt_sample(v, shapes, starts, proj.uv.reshape({B * N, Q, Z, 2}), w, {3, 5});
  } else {
    auto off = sca->sampling_offsets(q).reshape({B, 1, Q, H, 1, Z, P / Z, 2});
    auto w = torch::softmax(sca->attention_weights(q).reshape({B, 1, Q, H, P}), -1)
                 .expand({B, N, Q, H, P})
                 .reshape({B * N, Q, H, 1, P});
    auto loc = proj.uv.reshape({B, N, Q, 1, 1, Z, 1, 2}) +
               off / torch::tensor({6.0f, 4.0f}).reshape({1, 1, 1, 1, 1, 1, 1, 2});
    auto v = sca->value_proj(value).reshape({B * N, 24, H, C / H});
    dense = ops::ms_deform_attn(v, shapes, starts, loc.reshape({B * N, Q, H, 1, P, 2}), w);
  }
  auto hit = proj.hit.to(torch::kFloat).unsqueeze(-1);
  auto summed = (dense.reshape({B, N, Q, C}) * hit).sum(1);
  auto ref = q + sca->out_proj(summed / hit.sum(1).clamp_min(1.0));
  EXPECT_LT((out - ref).abs().max().item<float>(), 1e-5);
  EXPECT_TRUE(torch::equal(out[1], q[1]));
}

TEST(SpatialCrossAttention, GktRebatchedEqualsDense) {
  check_sca_matches_dense(SamplingKind::kGkt);
}
TEST(SpatialCrossAttention, DeformableRebatchedEqualsDense) {
  check_sca_matches_dense(SamplingKind::kDeformable);
}

TEST(BevFormerEncoder, TinyShapes) {
  auto f = test_util::make_frame(2, 2, 32, 48);
  BevFormerEncoder enc(BevFormerEncoderOptions(16, 6, 4, {-15, -30, 15, 30})
                           .num_cams(2)
                           .tsa_heads(4)
                           .deform_heads(4)
                           .num_layers(2));
  auto out = enc->forward({torch::randn({2, 2, 16, 4, 6})}, f.model2img, 32, 48, f.can_bus);
  ASSERT_EQ(out.sizes(), (Sizes{2, 24, 16}));
  EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
}

TEST(Decoder, HybridMaskIsBlockDiagonal) {
  auto m = hybrid_attention_mask(QueryGroups{2, 5}, 2, torch::kCPU);
  ASSERT_EQ(m.sizes(), (Sizes{10, 10}));
  EXPECT_FALSE(m[0][3].item<bool>());  // instance 0 and 1: both one-to-one
  EXPECT_TRUE(m[0][4].item<bool>());   // instance 0 vs 2
  EXPECT_FALSE(m[9][4].item<bool>());  // instance 4 vs 2: both one-to-many
  EXPECT_FALSE(hybrid_attention_mask(QueryGroups{3, 3}, 2, torch::kCPU).defined());
}

// The decoder's attention is torch::nn::MultiheadAttention's forward with
// its parameters (query = key), the blocked entries masked: same values and
// gradients as torch's, with rows enough for ops::linear's oneDNN path.
TEST(Decoder, MultiHeadAttentionMatchesTorch) {
  torch::manual_seed(4);
  const int64_t S = 64, N = 8, C = 64;
  torch::nn::MultiheadAttention attn(torch::nn::MultiheadAttentionOptions(C, 8));
  const auto qk = torch::randn({S, N, C}), v = torch::randn({S, N, C});
  ASSERT_GE(S * N * C * 2 * C, ops::kLinearFastMinMacs);
  auto blocked = hybrid_attention_mask(QueryGroups{20, 64}, 1, torch::kCPU);
  ASSERT_TRUE(blocked.defined());
  for (const auto& mask : {torch::Tensor(), blocked}) {
    // torch adds attn_mask to the logits: blocked -> -inf, open -> 0.
    torch::Tensor add;
    if (mask.defined())
      add = torch::zeros({S, S}).masked_fill_(mask, -std::numeric_limits<float>::infinity());
    attn->zero_grad();
    auto ref = std::get<0>(attn->forward(qk, qk, v, {}, false, add));
    ref.square().sum().backward();
    const auto ref_grad = attn->in_proj_weight.grad().clone();
    attn->zero_grad();
    auto out = multi_head_attention(*attn, qk, v, mask, /*training=*/false);
    out.square().sum().backward();
    EXPECT_LT((out - ref).abs().max().item<float>(), 1e-5) << mask.defined();
    EXPECT_LT((attn->in_proj_weight.grad() - ref_grad).abs().max().item<float>(),
              1e-4 * ref_grad.abs().max().item<float>())
        << mask.defined();
  }
}

void check_hybrid_independence(bool decoupled) {
  torch::manual_seed(3);
  const int64_t C = 16, P = 3, I = 5, Q = 2;
  MapDecoder dec(MapDecoderOptions(C, 3)
                     .num_layers(2)
                     .points_per_instance(P)
                     .num_heads(4)
                     .num_points(2)
                     .ffn_dims(32)
                     .decoupled(decoupled)
                     .contrastive_dims(8));
  dec->eval();
  auto query = torch::randn({1, I * P, C}), pos = torch::randn({1, I * P, C});
  auto ref = torch::rand({1, I * P, 2}) * 0.8 + 0.1;
  auto bev = torch::randn({1, 6 * 4, C});
  auto a = dec->forward(query, pos, ref, bev, 6, 4, QueryGroups{Q, I});
  ASSERT_EQ(a.cls_logits.sizes(), (Sizes{2, 1, I, 3}));
  ASSERT_EQ(a.points.sizes(), (Sizes{2, 1, I, P, 2}));
  ASSERT_EQ(a.embeddings.sizes(), (Sizes{1, Q, 8}));
  // Changing a one-to-many query leaves the one-to-one outputs unchanged…
  auto q2 = query.clone();
  q2.narrow(1, Q * P, P).add_(1.0);
  auto b = dec->forward(q2, pos, ref, bev, 6, 4, QueryGroups{Q, I});
  EXPECT_TRUE(
      torch::allclose(a.cls_logits.narrow(2, 0, Q), b.cls_logits.narrow(2, 0, Q), 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(a.points.narrow(2, 0, Q), b.points.narrow(2, 0, Q), 1e-5, 1e-6));
  EXPECT_FALSE(torch::allclose(a.cls_logits.narrow(2, Q, I - Q), b.cls_logits.narrow(2, Q, I - Q)));
  // …but without the mask (one group) it does not.
  auto c = dec->forward(q2, pos, ref, bev, 6, 4, QueryGroups{I, I});
  auto d = dec->forward(query, pos, ref, bev, 6, 4, QueryGroups{I, I});
  EXPECT_FALSE(torch::allclose(c.cls_logits.narrow(2, 0, Q), d.cls_logits.narrow(2, 0, Q)));
  // Points stay inside (0, 1) and the classification prior is 0.01.
  EXPECT_TRUE(((a.points > 0) & (a.points < 1)).all().item<bool>());
  EXPECT_NEAR(dec->cls_branches[0]->as<MlpImpl>()->last->bias[0].item<float>(), -std::log(99.0),
              1e-5);
}

TEST(Decoder, JointHybridGroupsAreIndependent) { check_hybrid_independence(false); }
TEST(Decoder, DecoupledHybridGroupsAreIndependent) { check_hybrid_independence(true); }

TEST(Vppsm, TopCellsAndPrincipalAxisOrder) {
  auto maps = torch::zeros({1, 1, 4, 5});
  maps[0][0][1][2] = 3.0;
  maps[0][0][3][4] = 2.0;
  auto [idx, pts] = select_top_cells(maps, 2);
  EXPECT_EQ(idx[0][0][0].item<int64_t>(), 7);
  EXPECT_EQ(idx[0][0][1].item<int64_t>(), 19);
  EXPECT_TRUE(torch::allclose(pts[0][0][0], torch::tensor({0.5f, 0.375f})));
  // Points on a line, shuffled: the order sorts them along the line.
  auto t = torch::tensor({0.3f, 0.9f, 0.1f, 0.5f, 0.7f});
  auto line = torch::stack({t, 1.0f - t * 0.5f}, -1).view({1, 1, 5, 2});
  auto perm = principal_axis_order(line, 30.0, 60.0);
  auto sorted = t.index_select(0, perm[0][0]);
  auto diffs = sorted.narrow(0, 1, 4) - sorted.narrow(0, 0, 4);
  EXPECT_TRUE(((diffs > 0).all() | (diffs < 0).all()).item<bool>());
}

TEST(Vppsm, TinyForwardGathersFpos) {
  torch::manual_seed(0);
  Vppsm v(VppsmOptions(16, 3, 4, 3)
              .num_o2m_instances(5)
              .trunk_width(8)
              .head_channels(8)
              .position_encoding(false));
  v->eval();
  auto bev = torch::randn({2, 16, 16, 8});
  auto out = v->forward(bev, {-15, -30, 15, 30});
  ASSERT_EQ(out.instance_maps.sizes(), (Sizes{2, 3, 16, 8}));
  ASSERT_EQ(out.semantic_logits.sizes(), (Sizes{2, 4, 16, 8}));
  ASSERT_EQ(out.o2o.query_pos.sizes(), (Sizes{2, 12, 16}));
  ASSERT_EQ(out.o2m.reference_points.sizes(), (Sizes{2, 20, 2}));
  // Without PE the query position is F_pos at the selected cell.
  const int64_t cell = out.o2o.indices[1][2][3].item<int64_t>();
  EXPECT_TRUE(torch::allclose(out.o2o.query_pos[1][11], out.f_pos[1].flatten(1).select(1, cell)));
  // The reference point is that cell's centre.
  const double u = (static_cast<double>(cell % 8) + 0.5) / 8.0;
  EXPECT_NEAR(out.o2o.reference_points[1][11][0].item<float>(), u, 1e-6);
}

TEST(Lss, FrustumThroughTheCameraAndPooling) {
  auto f = test_util::make_frame(1, 2, 32, 48);
  // Pixel grid of 3 × 5 over a 33 × 49 image: pixel (24, 16) is the centre.
  auto pts = lss_frustum_points(f.intrinsics, f.cam2model, torch::tensor({10.0f}), 3, 5, 33, 49);
  ASSERT_EQ(pts.sizes(), (Sizes{1, 2, 1, 3, 5, 3}));
  auto K = f.intrinsics.clone();
  K.select(3, 2).narrow(2, 0, 2).copy_(torch::tensor({24.0f, 16.0f}));
  pts = lss_frustum_points(K, f.cam2model, torch::tensor({10.0f}), 3, 5, 33, 49);
  EXPECT_TRUE(torch::allclose(pts[0][0][0][1][2], torch::tensor({0.0f, 10.0f, 1.5f}), 1e-4, 1e-4));
  Lss lss(LssOptions(16, 8, 4, {-15, -30, 15, 30}).dbound({1.0, 9.0, 2.0}).aspp_mid(8));
  LssCameraInputs cams;
  cams.intrinsics = f.intrinsics;
  cams.cam2model = f.cam2model;
  cams.img_aug = f.img_aug;
  auto out = lss->forward(torch::randn({1, 2, 16, 4, 6}), cams, 32, 48);
  ASSERT_EQ(out.bev.sizes(), (Sizes{1, 16, 8, 4}));
  ASSERT_EQ(out.depth.sizes(), (Sizes{1, 2, 4, 4, 6}));
  EXPECT_TRUE(torch::allclose(out.depth.sum(2), torch::ones({1, 2, 4, 6}), 1e-5, 1e-5));
}

TEST(TemporalFusion, AlignmentAndFusion) {
  const std::vector<double> pc{-15, -30, 15, 30};
  auto prev = torch::randn({1, 2, 4, 2});  // cells of 15 m × 15 m
  auto eye = torch::eye(3).unsqueeze(0);
  EXPECT_TRUE(torch::allclose(align_bev(prev, eye, pc), prev, 1e-5, 1e-5));
  // The ego moved 15 m forward: the previous row i + 1 is now row i.
  auto fwd = eye.clone();
  fwd[0][1][2] = -15.0;  // prev → cur: y_cur = y_prev − 15
  auto a = align_bev(prev, fwd, pc);
  EXPECT_TRUE(torch::allclose(a.narrow(2, 0, 3), prev.narrow(2, 1, 3), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(a.narrow(2, 3, 1), torch::zeros({1, 2, 1, 2})));
  for (bool gru : {false, true}) {
    TemporalFusion fuse(TemporalFusionOptions(16, 4, 2, pc).gru(gru).num_heads(4));
    auto out = fuse->forward(torch::randn({1, 16, 4, 2}), torch::randn({1, 16, 4, 2}), fwd);
    ASSERT_EQ(out.sizes(), (Sizes{1, 16, 4, 2}));
  }
}

}  // namespace
}  // namespace dtcl::models
