// Prediction helpers: results files round-trip through the MapTR reader with
// provenance, the split hash, and the summary's layout.
#include <gtest/gtest.h>

#include <cmath>

#include "eval/map_json.h"
#include "predict/predict.h"
#include "test_paths.h"
#include "train/experiment_config.h"

namespace dtcl::predict {
namespace {

TEST(Predict, SplitHashDependsOnNameAndTokenOrder) {
  EXPECT_EQ(split_hash("a", {"x", "y"}), split_hash("a", {"x", "y"}));
  EXPECT_NE(split_hash("a", {"x", "y"}), split_hash("a", {"y", "x"}));
  EXPECT_NE(split_hash("a", {"x", "y"}), split_hash("b", {"x", "y"}));
  // Token boundaries count: ["xy"] is not ["x", "y"].
  EXPECT_NE(split_hash("a", {"xy"}), split_hash("a", {"x", "y"}));
}

TEST(Predict, ResultsJsonRoundTripsWithProvenance) {
  train::ExperimentConfig cfg;
  SplitPredictions p;
  p.tokens = {"s0", "s1"};
  p.preds = {{{2, 0.75, {{1.0, 2.0}, {3.0, 4.0}}}}, {}};
  p.gts = {{}, {}};
  // Scene and model-frame pose per sample (for C-mAP): ego2global ·
  // model2ego of the frame.
  data::FrameInfo f;
  f.scene = "scene-0007";
  f.model2ego.translation = Eigen::Vector3d(0.9, 0.0, 1.8);
  f.ego2global.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  f.ego2global.translation = Eigen::Vector3d(100.0, 200.0, 0.0);
  p.frames = {sequence_frame(f), sequence_frame(f)};
  EXPECT_EQ(p.frames[0].scene, "scene-0007");
  EXPECT_NEAR(p.frames[0].pose.translation[0], 100.0 + 0.9 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(p.frames[0].pose.translation[1], 200.0 + 0.9 * std::sin(0.5), 1e-12);
  EXPECT_NEAR(p.frames[0].pose.rotation[1], -std::sin(0.5), 1e-12);  // row-major R(0, 1)
  const std::string path = test::make_temp_dir("inference_results") + "/r.json";
  write_results_json(path, p, cfg.data.classes, "cfg123", "ds456", "ckpt.ckpt");
  const auto rf = eval::read_results_file(path, cfg.data.classes);
  EXPECT_EQ(rf.tokens, p.tokens);
  ASSERT_EQ(rf.vectors[0].size(), 1u);
  EXPECT_EQ(rf.vectors[0][0].label, 2);
  EXPECT_DOUBLE_EQ(rf.vectors[0][0].score, 0.75);
  EXPECT_DOUBLE_EQ(rf.vectors[0][0].points[1].y, 4.0);
  EXPECT_TRUE(rf.vectors[1].empty());
  EXPECT_EQ(rf.meta["config_hash"], "cfg123");
  EXPECT_EQ(rf.meta["dataset_cache_hash"], "ds456");
  EXPECT_EQ(rf.meta["checkpoint"], "ckpt.ckpt");
  ASSERT_TRUE(rf.sequence.present());
  EXPECT_EQ(rf.sequence.frames[1].scene, "scene-0007");
  EXPECT_EQ(rf.sequence.frames[1].pose.translation, p.frames[1].pose.translation);
  EXPECT_EQ(rf.sequence.frames[1].pose.rotation, p.frames[1].pose.rotation);
}

TEST(Predict, SummaryAveragesThresholdsPerClass) {
  eval::EvalResult r;
  r.class_names = {"divider", "boundary"};
  r.ap_mean = {0.25, 0.5};
  r.map = 0.375;
  const nlohmann::json j = eval_summary(r, 12.5);
  EXPECT_DOUBLE_EQ(j["mAP"].get<double>(), 0.375);
  EXPECT_DOUBLE_EQ(j["AP"]["divider"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(j["AP"]["boundary"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["fps"].get<double>(), 12.5);
}

TEST(Predict, FpsCountsSamplesPerForwardSecond) {
  SplitPredictions p;
  EXPECT_EQ(p.fps(), 0.0);
  p.tokens = {"a", "b", "c", "d"};
  p.forward_seconds = 2.0;
  EXPECT_DOUBLE_EQ(p.fps(), 2.0);
}

}  // namespace
}  // namespace dtcl::predict
