// `dtcl train --dump-step`: one optimiser step recorded in the fixed
// dtcl-step-1 layout, and that record replayed with MapTR's rules by
// tools/replay_step.py (an implementation of MapTR's assigner and losses
// written from its source): the same assignment and every detection term
// within 1e-4.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "synth/synth_dataset.h"
#include "synth_test_options.h"
#include "test_paths.h"
#include "train/map_task.h"
#include "train/run_training.h"

namespace dtcl::train {
namespace {

namespace fs = std::filesystem;

const std::string& world() { return test::synth_world("step_record_ds", 4, 3, 5); }

ResolvedConfig config() {
  return load_experiment(
      world() + "/config.yaml",
      {"data.batch_size=2", "train.accumulate=2", "model.num_queries=8", "data.image_scale=0.25",
       "model.embed_dims=32", "model.vppsm.enabled=false", "loss.vppsm.enabled=false",
       "loss.aifcl.enabled=false", "loss.mcl.enabled=false", "model.contrastive_dims=0",
       "data.history_frames=0", "data.rasters=false", "model.grid_mask.enabled=true",
       "model.grid_mask.prob=1.0"});
}

nlohmann::json record(const std::string& dir) {
  const ResolvedConfig rc = config();
  RunOptions o;
  o.work_dir = test::make_temp_dir("step_record_work");
  o.single_step = true;
  MapTaskOptions mo;
  mo.record_dir = dir;
  mo.config_hash = rc.hash;
  mo.load_pretrained = false;
  const TrainResult r = run_training(rc, o, map_task_factory(mo));
  EXPECT_EQ(r.end_iter, 1);
  std::ifstream f(dir + "/index.json");
  return nlohmann::json::parse(f);
}

TEST(StepRecord, LayoutOfTheRecord) {
  const std::string dir = test::make_temp_dir("step_record");
  const auto j = record(dir);
  const ResolvedConfig rc = config();
  EXPECT_EQ(j["format"], "dtcl-step-1");
  EXPECT_EQ(j["config_hash"], rc.hash);
  ASSERT_EQ(j["samples"].size(), 4u);  // batch 2 x accumulate 2
  double sum = 0;
  for (const auto& [k, v] : j["terms"].items()) sum += v.get<double>();
  EXPECT_NEAR(sum, j["total"].get<double>(), 1e-6 * std::abs(sum));
  EXPECT_TRUE(j["terms"].contains("d0.loss_cls"));
  EXPECT_EQ(j["terms"]["loss_bbox"].get<double>(), 0.0);  // MapTR's weight-0 box terms
  const auto& files = j["files"];
  for (const char* f : {"s0_img.npy", "s3_img.npy", "s0_lidar2img.npy", "s0_can_bus.npy",
                        "s0_gt_labels.npy", "s0_gt_shifts.npy", "pred_cls.npy", "pred_pts.npy",
                        "assign_l0_s0.npy", "assign_l1_s3.npy"}) {
    ASSERT_TRUE(files.contains(f)) << f;
    EXPECT_TRUE(fs::is_regular_file(dir + "/" + f)) << f;
  }
  EXPECT_EQ(files["s0_lidar2img.npy"]["dtype"], "float64");
  EXPECT_EQ(files["s0_can_bus.npy"]["shape"], nlohmann::json::array({18}));
  EXPECT_EQ(files["pred_cls.npy"]["shape"][1], 4);  // [L, B over the step, Q, C]
  EXPECT_EQ(files["s0_gt_labels.npy"]["dtype"], "int64");
  // Gradients carry MapTR's checkpoint names.
  EXPECT_TRUE(files.contains("grad/img_backbone.conv1.weight.npy"));
  EXPECT_TRUE(files.contains("grad/pts_bbox_head.cls_branches.0.0.weight.npy"));
  bool any_ours = false;
  for (const auto& [k, v] : files.items()) any_ours |= k.rfind("grad/ours/", 0) == 0;
  (void)any_ours;
  // A GT polyline file per instance.
  EXPECT_TRUE(files.contains("s0_gt_pts_0.npy"));
  EXPECT_EQ(files["s0_gt_pts_0.npy"]["shape"][1], 2);
}

// The DTCLMapper-tiny config records what its own terms compared: VPPSM's
// selected cells, reference points and weights, AIFCL's instances and sets,
// MCL's current and warped history grids.
TEST(StepRecord, DtclTermsLeaveTheirInputs) {
  const std::string dir = test::make_temp_dir("step_record_dtcl");
  const ResolvedConfig rc = load_experiment(world() + "/config.yaml", {"data.image_scale=0.25"});
  RunOptions o;
  o.single_step = true;
  o.work_dir = dir;
  MapTaskOptions mo;
  mo.record_dir = dir;
  mo.config_hash = rc.hash;
  mo.load_pretrained = false;
  ASSERT_EQ(run_training(rc, o, map_task_factory(mo)).end_iter, 1);
  std::ifstream f(dir + "/index.json");
  const auto j = nlohmann::json::parse(f);
  const auto& files = j["files"];
  for (const char* name :
       {"dtcl_vppsm_indices.npy", "dtcl_vppsm_reference_points.npy", "dtcl_vppsm_weights.npy",
        "dtcl_mcl_current.npy", "dtcl_mcl_history0.npy", "dtcl_mcl_valid0.npy",
        "dtcl_aifcl_current_s0_embeddings.npy", "dtcl_aifcl_history_s0_centres.npy",
        "dtcl_aifcl_negatives_from_s0.npy", "dtcl_history0_cls.npy", "dtcl_embeddings.npy"}) {
    EXPECT_TRUE(files.contains(name)) << name;
  }
  const int64_t B = j["samples"].size();
  EXPECT_EQ(files["dtcl_vppsm_indices.npy"]["dtype"], "int64");
  EXPECT_EQ(files["dtcl_vppsm_indices.npy"]["shape"][0], B);
  EXPECT_EQ(files["dtcl_vppsm_indices.npy"]["shape"][1], rc.config.model.num_queries);
  EXPECT_EQ(files["dtcl_mcl_current.npy"]["shape"][1], 3);  // classes
  EXPECT_TRUE(j["terms"].contains("loss_cst"));
  EXPECT_TRUE(j["terms"].contains("loss_mo"));
  EXPECT_TRUE(j["terms"].contains("loss_vppsm_seg"));
}

TEST(StepRecord, ReplaysWithMapTRsRules) {
  if (std::system("/usr/bin/python3 -c 'import torch, numpy' > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with torch (python3-torch) is not installed";
  }
  const std::string dir = test::make_temp_dir("step_replay");
  (void)record(dir);
  const std::string cmd = "/usr/bin/python3 " + test::source_dir() + "/tools/replay_step.py " +
                          dir + " --pc-range -15 -30 15 30 > " + dir + "/replay.txt 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream f(dir + "/replay.txt");
  const std::string out((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find(" 0 failed"), std::string::npos) << out;
}

}  // namespace
}  // namespace dtcl::train
