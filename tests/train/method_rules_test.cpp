// The cross-section rules of train/method_rules.h: each broken rule is an
// error at load, naming the key to change.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "test_paths.h"
#include "train/experiment_config.h"
#include "train/method_rules.h"

namespace dtcl::train {
namespace {

ExperimentConfig load(const std::string& name, std::vector<std::string> sets = {}) {
  return load_experiment(test::source_dir() + "/configs/" + name + ".yaml", sets).config;
}

const std::string kB = "dtcl_b_nusc";

TEST(MethodRules, ShippedConfigsNameTheirMethod) {
  const auto l = load("dtcl_l_nusc");
  EXPECT_TRUE(l.loss.depth.enabled);
  EXPECT_TRUE(l.data.depth);
  EXPECT_EQ(l.model.view_transformer.kind, models::ViewTransformerKind::kLss);
  const auto base = load("maptr_baseline_nusc");
  EXPECT_FALSE(base.loss.one2many.enabled || base.loss.vppsm.enabled || base.loss.aifcl.enabled ||
               base.loss.mcl.enabled || base.loss.depth.enabled);
  EXPECT_EQ(base.data.history_frames, 0);
  EXPECT_FALSE(training_uses_history(base));
  for (const std::string n : {"dtcl_b_av2", "dtcl_l_av2", "maptr_baseline_av2"}) {
    const auto a = load(n);
    EXPECT_EQ(a.data.cameras.size(), 7u) << n;
    EXPECT_DOUBLE_EQ(a.data.image_scale, 0.3) << n;
    EXPECT_EQ(a.loss.mcl.canvas, (std::vector<int>{200, 400})) << n;
    EXPECT_EQ(a.train.epochs, 6) << n;
  }
  const auto b = load(kB);
  EXPECT_EQ(b.train.epochs, 24);
  EXPECT_EQ(b.train.optimizer.reference_batch, 16);
  EXPECT_EQ(b.train.accumulate * b.data.batch_size, 16);
  EXPECT_EQ(b.model.backbone.pretrained, "weights/resnet50-0676ba61.pth");
  EXPECT_TRUE(training_uses_history(b));
  EXPECT_FALSE(inference_uses_history(b));
}

TEST(MethodRules, DepthLossNeedsLssDepthTargetsAndMatchingBins) {
  DTCL_EXPECT_THROW_WITH(load(kB, {"loss.depth.enabled=true"}),
                         "loss.depth.enabled: the depth loss needs the LSS depth output: set "
                         "model.view_transformer.kind: lss or loss.depth.enabled: false");
  DTCL_EXPECT_THROW_WITH(load("dtcl_l_nusc", {"data.depth=false"}),
                         "loss.depth.enabled: the depth loss needs LiDAR depth targets: set "
                         "data.depth: true");
  DTCL_EXPECT_THROW_CONTAINS(load("dtcl_l_nusc", {"loss.depth.step=1.0"}),
                             "loss.depth: bins [dmin 1, dmax 35, step 1] must equal "
                             "model.view_transformer.lss.dbound [1, 35, 0.5]");
}

TEST(MethodRules, MapTRv2ConfigsCarryItsAuxiliarySupervision) {
  for (const std::string n : {"maptrv2_nusc", "maptrv2_av2"}) {
    const auto c = load(n);
    EXPECT_TRUE(c.model.aux_seg.bev && c.model.aux_seg.pv && c.data.aux_seg.bev &&
                c.data.aux_seg.pv)
        << n;
    EXPECT_EQ(c.model.aux_seg.classes, 1) << n;  // seg_classes
    EXPECT_DOUBLE_EQ(c.loss.seg.pos_weight, 4.0) << n;
    EXPECT_DOUBLE_EQ(c.loss.seg.weight, 1.0) << n;
    EXPECT_DOUBLE_EQ(c.loss.pv_seg.pos_weight, 1.0) << n;
    EXPECT_DOUBLE_EQ(c.loss.pv_seg.weight, 2.0) << n;
    EXPECT_EQ(c.data.aux_seg.bev_thickness, 3) << n;
    EXPECT_EQ(c.data.aux_seg.pv_thickness, 1) << n;
    EXPECT_EQ(c.data.aux_seg.pv_down_sample, 32) << n;
  }
  const auto nusc = load("maptrv2_nusc");
  EXPECT_EQ(nusc.loss.depth.form, losses::DepthLossForm::kTrueBin);
  EXPECT_DOUBLE_EQ(nusc.loss.depth.weight, 3.0);
  EXPECT_DOUBLE_EQ(nusc.data.aux_seg.pv_z, -1.6);
  const auto av2 = load("maptrv2_av2");
  EXPECT_FALSE(av2.loss.depth.enabled || av2.data.depth);  // no gt_depth in its pipeline
  EXPECT_EQ(av2.model.view_transformer.lss.z_range, (std::vector<double>{-5.0, 3.0}));
  EXPECT_EQ(av2.train.schedule.warmup_iters, 200);
  EXPECT_EQ(av2.data.bev_h, 100);
  EXPECT_EQ(load("dtcl_l_nusc").loss.depth.form, losses::DepthLossForm::kAllBins);
}

TEST(MethodRules, AuxSegLossesNeedTheirHeadsAndMasks) {
  const std::string v2 = "maptrv2_nusc";
  DTCL_EXPECT_THROW_WITH(load(v2, {"model.aux_seg.bev=false"}),
                         "loss.seg.enabled: needs its head: set model.aux_seg.bev: true");
  DTCL_EXPECT_THROW_WITH(load(v2, {"data.aux_seg.pv=false"}),
                         "loss.pv_seg.enabled: needs its masks: set data.aux_seg.pv: true");
  DTCL_EXPECT_THROW_WITH(load(v2, {"loss.pv_seg.enabled=false"}),
                         "model.aux_seg.pv: the head trains only through loss.pv_seg, which is "
                         "off: set loss.pv_seg.enabled: true or model.aux_seg.pv: false");
  DTCL_EXPECT_THROW_WITH(load(v2, {"model.aux_seg.classes=2"}),
                         "model.aux_seg.classes: expected 1 (any map element) or 3 (one per "
                         "data.classes), got 2");
  DTCL_EXPECT_THROW_WITH(load(v2, {"data.aux_seg.pv_down_sample=16"}),
                         "data.aux_seg.pv_down_sample: must equal the stride of the last FPN "
                         "level (32 px), got 16");
  EXPECT_NO_THROW(load(v2, {"model.aux_seg.classes=3"}));
}

TEST(MethodRules, VppsmLossNeedsTheModuleAndRasters) {
  DTCL_EXPECT_THROW_WITH(load(kB, {"model.vppsm.enabled=false"}),
                         "loss.vppsm.enabled: the VPPSM losses need model.vppsm.enabled: true (or "
                         "set loss.vppsm.enabled: false)");
  DTCL_EXPECT_THROW_WITH(load(kB, {"data.rasters=false"}),
                         "loss.vppsm.enabled: the VPPSM losses need raster targets: set "
                         "data.rasters: true");
  DTCL_EXPECT_THROW_WITH(
      load(kB, {"loss.vppsm.seg_class_weights=[1, 3]"}),
      "loss.vppsm.seg_class_weights: expected 4 weights (background first), got 2");
}

TEST(MethodRules, AifclNeedsItsHeadAndHistoryAndTheHeadNeedsAifcl) {
  DTCL_EXPECT_THROW_WITH(load(kB, {"model.contrastive_dims=0"}),
                         "loss.aifcl.enabled: AIFCL needs the contrastive head: set "
                         "model.contrastive_dims > 0");
  DTCL_EXPECT_THROW_WITH(load(kB, {"data.history_frames=0"}),
                         "loss.aifcl.enabled: AIFCL contrasts with history frames: set "
                         "data.history_frames >= 1");
  DTCL_EXPECT_THROW_CONTAINS(load(kB, {"loss.aifcl.enabled=false"}),
                             "model.contrastive_dims: the contrastive head trains only through "
                             "AIFCL, which is off");
}

TEST(MethodRules, MclNeedsHistoryAndACanvasCoveringTheRange) {
  DTCL_EXPECT_THROW_WITH(
      load(kB, {"loss.aifcl.enabled=false", "model.contrastive_dims=0", "data.history_frames=0"}),
      "loss.mcl.enabled: MCL compares with history frames: set data.history_frames >= 1");
  DTCL_EXPECT_THROW_WITH(load(kB, {"loss.mcl.canvas=[200, 100]"}),
                         "loss.mcl.canvas: expected [400, 200] to cover data.pc_range at 0.15 m, "
                         "got [200, 100]");
  // The AV2 range needs the AV2 canvas: the nuScenes one is refused at load.
  DTCL_EXPECT_THROW_WITH(load("dtcl_b_av2", {"loss.mcl.canvas=[400, 200]"}),
                         "loss.mcl.canvas: expected [200, 400] to cover data.pc_range at 0.15 m, "
                         "got [400, 200]");
}

TEST(MethodRules, OneToManyLossAndHybridQueriesGoTogether) {
  DTCL_EXPECT_THROW_WITH(load(kB, {"model.hybrid.num_queries=0"}),
                         "loss.one2many.enabled: the one-to-many loss needs hybrid queries: set "
                         "model.hybrid.num_queries > 0");
  DTCL_EXPECT_THROW_CONTAINS(load(kB, {"loss.one2many.enabled=false"}),
                             "model.hybrid.num_queries: hybrid queries train only through the "
                             "one-to-many loss, which is off");
}

TEST(MethodRules, HistoryFramesNeedAConsumerAndLayerWeightsTheLayers) {
  DTCL_EXPECT_THROW_WITH(load("maptr_baseline_nusc", {"data.history_frames=1"}),
                         "data.history_frames: is 1 but nothing consumes history frames "
                         "(loss.aifcl, loss.mcl and model.fusion.kind are off): set "
                         "data.history_frames: 0");
  // Temporal fusion consumes history: the baseline with a GRU loads.
  EXPECT_NO_THROW(load("maptr_baseline_nusc", {"data.history_frames=1", "model.fusion.kind=gru"}));
  DTCL_EXPECT_THROW_WITH(load(kB, {"loss.layer_weights=[1, 1]"}),
                         "loss.layer_weights: expected 6 weights (one per decoder layer, "
                         "model.num_decoder_layers), got 2");
}

TEST(MethodRules, TheDeadHybridRepeatKeyIsGone) {
  DTCL_EXPECT_THROW_CONTAINS(load(kB, {"model.hybrid.gt_repeat=6"}), "model.hybrid.gt_repeat");
}

// The view transformer has one section per kind (only the chosen one is
// validated) and the temporal fusion its own: the keys of the old layout are
// errors naming their new place, in a file and in --set.
TEST(ConfigKeys, MovedKeysNameTheirNewPlace) {
  DTCL_EXPECT_THROW_WITH(load("dtcl_b_nusc", {"model.view_transformer.gkt_kernel=[3, 3]"}),
                         "--set model.view_transformer.gkt_kernel: this key moved to "
                         "model.view_transformer.gkt.kernel");
  DTCL_EXPECT_THROW_WITH(load("dtcl_b_nusc", {"model.temporal_fusion=gru"}),
                         "--set model.temporal_fusion: this key moved to model.fusion.kind");
  const std::string dir = test::make_temp_dir("moved_keys");
  io::write_file_atomic(dir + "/old.yaml", "_base_: [" + test::source_dir() +
                                               "/configs/dtcl_l_nusc.yaml]\nmodel:\n"
                                               "  view_transformer:\n    lss_downsample: 1\n");
  DTCL_EXPECT_THROW_WITH(load_experiment(dir + "/old.yaml"),
                         "model.view_transformer.lss_downsample: this key moved to "
                         "model.view_transformer.lss.downsample");
  // The new keys load, and another kind's section is not read for LSS.
  EXPECT_EQ(load("dtcl_l_nusc", {"model.view_transformer.lss.downsample=1"})
                .model.view_transformer.lss.downsample,
            1);
  EXPECT_NO_THROW(load("dtcl_l_nusc", {"model.view_transformer.bevformer.deform_points=7"}));
}

}  // namespace
}  // namespace dtcl::train
