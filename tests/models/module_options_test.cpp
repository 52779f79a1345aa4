// Each module's options come from its own config section (the `from`
// beside each module): every key of the section lands in its option, the
// model-wide sizes come from the arguments, and another kind's section is
// not read.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "data/model_data_spec.h"
#include "models/bev_former_encoder.h"
#include "models/grid_mask.h"
#include "models/lss.h"
#include "models/map_decoder.h"
#include "models/model_config.h"
#include "models/resnet.h"
#include "models/temporal_fusion.h"
#include "models/vppsm.h"

namespace dtcl::models {
namespace {

data::ModelDataSpec spec() {
  data::ModelDataSpec d;
  d.pc_range = {-10.0, -20.0, 10.0, 20.0};
  d.num_classes = 4;
  d.bev_h = 12;
  d.bev_w = 6;
  d.num_cams = 3;
  return d;
}

TEST(ModuleOptions, BackboneBuildsUpToTheLastStageTheNeckReads) {
  BackboneConfig b;
  b.depth = 34;
  b.base_width = 16;
  b.out_indices = {0, 2};
  b.frozen_stages = -1;
  b.norm_eval = false;
  b.fold_frozen_batchnorm = false;
  const ResNetOptions o = ResNetOptions::from(b);
  EXPECT_EQ(o.depth(), 34);
  EXPECT_EQ(o.num_stages(), 3);  // stages 0..2: layer4 would reach no loss
  EXPECT_EQ(o.base_width(), 16);
  EXPECT_EQ(o.out_indices(), (std::vector<int>{0, 2}));
  EXPECT_EQ(o.frozen_stages(), -1);
  EXPECT_FALSE(o.norm_eval());
  EXPECT_FALSE(o.fold_frozen_batchnorm());
}

TEST(ModuleOptions, GktAndBevFormerReadOnlyTheirOwnSection) {
  ViewTransformerConfig vt;
  vt.gkt.num_layers = 2;
  vt.gkt.z_range = {-1.0, 3.0};
  vt.gkt.kernel = {1, 7};
  vt.gkt.tsa_heads = 2;
  vt.bevformer.num_layers = 5;
  vt.bevformer.deform_heads = 2;
  vt.bevformer.deform_points = 12;
  const auto g = BevFormerEncoderOptions::from(vt.gkt, 32, 2, spec());
  EXPECT_EQ(g.embed_dims(), 32);
  EXPECT_EQ(g.bev_h(), 12);
  EXPECT_EQ(g.bev_w(), 6);
  EXPECT_EQ(g.pc_range(), spec().pc_range);
  EXPECT_EQ(g.num_cams(), 3);
  EXPECT_EQ(g.num_levels(), 2);
  EXPECT_EQ(g.num_layers(), 2);
  EXPECT_EQ(g.z_range(), (std::vector<double>{-1.0, 3.0}));
  EXPECT_EQ(g.sampling(), SamplingKind::kGkt);
  EXPECT_EQ(g.kernel_h(), 1);
  EXPECT_EQ(g.kernel_w(), 7);
  EXPECT_EQ(g.tsa_heads(), 2);
  EXPECT_EQ(g.deform_heads(), BevFormerEncoderOptions(1, 1, 1, {}).deform_heads());  // default

  const auto b = BevFormerEncoderOptions::from(vt.bevformer, 32, 1, spec());
  EXPECT_EQ(b.sampling(), SamplingKind::kDeformable);
  EXPECT_EQ(b.num_layers(), 5);
  EXPECT_EQ(b.deform_heads(), 2);
  EXPECT_EQ(b.deform_points(), 12);
  EXPECT_EQ(b.tsa_heads(), 8);  // bevformer's own default, not gkt's 2
}

TEST(ModuleOptions, LssFusionVppsmDecoderAndGridMask) {
  ModelConfig m;
  m.embed_dims = 48;
  m.num_queries = 7;
  m.num_points_per_line = 9;
  m.num_decoder_layers = 3;
  m.contrastive_dims = 0;
  m.hybrid.num_queries = 5;
  m.view_transformer.lss.dbound = {2.0, 10.0, 1.0};
  m.view_transformer.lss.downsample = 1;
  m.view_transformer.lss.voxel_trunc = true;
  m.view_transformer.lss.geometry = LssGeometry::kMapTRv2;
  m.fusion.kind = TemporalFusionKind::kGru;
  m.fusion.num_points = 2;
  m.vppsm.point_order = PointOrder::kScore;
  m.vppsm.weight_module = false;
  m.decoder.memory_efficient_attention = false;
  m.decoder.decoupled_self_attention = true;
  m.grid_mask.enabled = true;
  m.grid_mask.prob = 0.25;
  m.grid_mask.mode = 0;

  const auto l = LssOptions::from(m.view_transformer.lss, m.embed_dims, spec());
  EXPECT_EQ(l.embed_dims(), 48);
  EXPECT_EQ(l.bev_h(), 12);
  EXPECT_EQ(l.dbound(), (std::vector<double>{2.0, 10.0, 1.0}));
  EXPECT_EQ(l.downsample(), 1);
  EXPECT_TRUE(l.truncate_voxel_index());
  EXPECT_EQ(l.geometry(), LssGeometry::kMapTRv2);

  const auto f = TemporalFusionOptions::from(m.fusion, m.embed_dims, spec());
  EXPECT_TRUE(f.gru());
  EXPECT_EQ(f.num_points(), 2);
  EXPECT_EQ(f.bev_w(), 6);

  const auto v = VppsmOptions::from(m, 4);
  EXPECT_EQ(v.embed_dims(), 48);
  EXPECT_EQ(v.num_instances(), 7);
  EXPECT_EQ(v.num_points(), 9);
  EXPECT_EQ(v.num_classes(), 4);
  EXPECT_EQ(v.num_o2m_instances(), 5);
  EXPECT_FALSE(v.principal_axis_order());
  EXPECT_FALSE(v.weight_module());

  const auto d = MapDecoderOptions::from(m, 4);
  EXPECT_EQ(d.num_layers(), 3);
  EXPECT_EQ(d.points_per_instance(), 9);
  EXPECT_EQ(d.contrastive_dims(), 0);
  EXPECT_TRUE(d.decoupled());
  EXPECT_EQ(d.attention_impl(), ops::KernelImpl::kReference);

  const GridMaskOptions g = GridMaskOptions::from(m.grid_mask);
  EXPECT_TRUE(g.enabled);
  EXPECT_EQ(g.prob, 0.25);
  EXPECT_EQ(g.mode, 0);
  EXPECT_TRUE(g.use_h && g.use_w);
}

}  // namespace
}  // namespace dtcl::models
