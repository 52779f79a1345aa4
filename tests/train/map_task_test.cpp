// The DTCLMapper TrainTask on a tiny generated synthetic dataset: real
// optimiser steps of the tiny model, batches built on the trainer's indices,
// the history frame, the non-finite guard hook and evaluation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "data/dataset_factory.h"
#include "eval/map_json.h"
#include "models/history_unroll.h"
#include "predict/predict.h"
#include "synth/synth_dataset.h"
#include "synth_test_options.h"
#include "test_paths.h"
#include "train/map_task.h"

namespace dtcl::train {
namespace {

namespace fs = std::filesystem;

// Two scenes of two key frames, shared by the tests of this file.
const std::string& dataset_root() { return test::synth_world("map_task_ds", 2, 2, 0); }

ExperimentConfig tiny_config(std::vector<std::string> extra = {}) {
  std::vector<std::string> sets{"data.batch_size=1", "model.num_queries=8", "data.image_scale=0.25",
                                "model.embed_dims=32"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  return load_experiment(dataset_root() + "/config.yaml", sets).config;
}

std::vector<torch::Tensor> snapshot(torch::nn::Module& m) {
  std::vector<torch::Tensor> v;
  for (const auto& p : m.parameters()) v.push_back(p.detach().clone());
  return v;
}

TEST(MapTask, LoadBuildsTheRequestedSamplesWithHistory) {
  const ExperimentConfig cfg = tiny_config();
  MapTask task(cfg, torch::kCPU);
  ASSERT_GE(task.num_train_samples(), 2);
  auto ds = data::make_dataset(cfg.data, cfg.data.train_split);
  task.load({{1}, 0});
  const data::Batch& b = task.batch();
  ASSERT_EQ(b.batch_size(), 1);
  EXPECT_EQ(b.current.tokens.at(0), ds->sample(1).current.token);
  // data.history_frames = 1: one history frame, the previous key frame.
  ASSERT_EQ(b.history.size(), 1u);
  EXPECT_EQ(b.history[0].images.sizes(), b.current.images.sizes());
  EXPECT_EQ(b.history2current.sizes(), (std::vector<int64_t>{1, 1, 4, 4}));
}

TEST(MapTask, PrefetchedBatchEqualsTheSynchronousOne) {
  const ExperimentConfig cfg = tiny_config({"data.photometric_aug=true"});
  MapTask task(cfg, torch::kCPU);
  ASSERT_GE(task.num_train_samples(), 2);
  task.load({{1}, 0});
  const data::Batch direct = task.batch();
  // Prefetched for the same indices: the same tensors (augmentation seeded
  // by the sample index, not by the thread that builds it).
  task.prefetch({{1}, 0});
  task.load({{1}, 0});
  EXPECT_EQ(task.batch().current.tokens, direct.current.tokens);
  EXPECT_TRUE(torch::equal(task.batch().current.images, direct.current.images));
  EXPECT_TRUE(
      torch::equal(task.batch().current.targets.points.at(0), direct.current.targets.points.at(0)));
  // A prefetch of other indices is dropped: load() still returns what it was asked for.
  task.prefetch({{0}, 0});
  task.load({{1}, 0});
  EXPECT_EQ(task.batch().current.tokens, direct.current.tokens);
  EXPECT_TRUE(torch::equal(task.batch().current.images, direct.current.images));
  task.prefetch({{0}, 0});
  task.load({{0}, 0});
  EXPECT_NE(task.batch().current.tokens, direct.current.tokens);
}

TEST(MapTask, HistoryPredictionsAreComputedWithoutGradient) {
  const ExperimentConfig cfg = tiny_config();
  MapTask task(cfg, torch::kCPU);
  task.load({{1}, 0});
  std::vector<models::MapPredictions> hist;
  const models::MapPredictions cur =
      models::forward_with_history(task.mapper(), task.batch(), &hist);
  ASSERT_EQ(hist.size(), 1u);
  ASSERT_TRUE(hist[0].cls_logits.defined());
  EXPECT_FALSE(hist[0].cls_logits.requires_grad());
  EXPECT_TRUE(cur.cls_logits.requires_grad());
  EXPECT_EQ(hist[0].cls_logits.sizes(), cur.cls_logits.sizes());
  // history[0] is a different frame, so its predictions differ.
  EXPECT_GT((hist[0].cls_logits - cur.cls_logits.detach()).abs().max().item<double>(), 0.0);
}

std::vector<torch::Tensor> buffers(torch::nn::Module& m) {
  std::vector<torch::Tensor> v;
  for (const auto& b : m.buffers()) v.push_back(b.detach().clone());
  return v;
}

// MapTR runs history frames in eval mode: no dropout, BatchNorm on its
// running statistics (left unchanged), no one-to-many queries; the model is
// back in training mode after.
TEST(MapTask, HistoryFramesRunInEvalModeAndLeaveBatchNormStatistics) {
  // The tiny config trains its BatchNorm (norm_eval false) and has dropout 0;
  // turn dropout on so a train-mode history pass would be visible.
  const ExperimentConfig cfg = tiny_config({"model.decoder.dropout=0.3"});
  MapTask task(cfg, torch::kCPU);
  task.load({{1}, 0});
  auto& model = task.mapper();
  // Reference: an eval-mode forward of the history frame from this state.
  models::MapPredictions ref;
  model->eval();
  {
    torch::NoGradGuard ng;
    ref = model->forward(task.batch().history[0]);
  }
  model->train();
  const auto before = buffers(*model);
  // The current frame alone in train mode, from the same state.
  (void)model->forward(task.batch().current);
  const auto after_current_only = buffers(*model);
  for (size_t i = 0; i < before.size(); ++i) model->buffers()[i].detach().copy_(before[i]);
  std::vector<models::MapPredictions> hist;
  (void)models::forward_with_history(model, task.batch(), &hist);
  EXPECT_TRUE(model->is_training());
  const auto after = buffers(*model);
  ASSERT_EQ(after.size(), after_current_only.size());
  size_t changed = 0;
  for (size_t i = 0; i < after.size(); ++i) {
    EXPECT_TRUE(torch::equal(after[i], after_current_only[i])) << "buffer " << i;
    if (!torch::equal(after[i], before[i])) ++changed;
  }
  EXPECT_GT(changed, 0u) << "the train-mode current frame updates BatchNorm statistics";
  // The history predictions equal the eval-mode forward of that frame.
  EXPECT_TRUE(torch::allclose(hist[0].cls_logits, ref.cls_logits, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(hist[0].points, ref.points, 1e-5, 1e-6));
  EXPECT_FALSE(hist[0].o2m_cls_logits.defined());
}

// Without temporal fusion nothing at evaluation reads history frames: they
// are not forwarded (a history frame that cannot run does not matter), while
// a temporal-fusion model does forward them.
TEST(MapTask, EvaluationForwardsHistoryOnlyForTemporalFusion) {
  const ExperimentConfig cfg = tiny_config();
  MapTask task(cfg, torch::kCPU);
  task.load({{1}, 0});
  data::Batch b = task.batch();
  b.history[0].images = torch::zeros({1});  // not a frame: a forward of it throws
  auto& model = task.mapper();
  model->eval();
  torch::NoGradGuard ng;
  EXPECT_NO_THROW(models::forward_with_history(model, b, nullptr));
  const ExperimentConfig fused = tiny_config({"model.fusion.kind=gru"});
  MapTask fused_task(fused, torch::kCPU);
  fused_task.load({{1}, 0});
  data::Batch fb = fused_task.batch();
  fb.history[0].images = torch::zeros({1});
  fused_task.mapper()->eval();
  EXPECT_ANY_THROW(models::forward_with_history(fused_task.mapper(), fb, nullptr));
}

// Every VPPSM part learns: the weight module H_w (whose input top-k
// detaches) and the one-to-many instance head get a gradient in the first
// step and move within a few.
TEST(MapTask, VppsmWeightModuleAndOneToManyHeadLearn) {
  const ExperimentConfig cfg =
      tiny_config({"model.hybrid.num_queries=6", "loss.one2many.enabled=true"});
  MapTask task(cfg, torch::kCPU);
  DistEnv env;
  Distributed single(env, std::chrono::seconds(10));
  auto& vp = task.mapper()->vppsm;
  ASSERT_TRUE(vp && vp->weight && vp->o2m_weight && vp->o2m_head);
  std::vector<std::pair<std::string, torch::Tensor>> watched;
  for (const auto& p : task.model().named_parameters()) {
    const std::string& n = p.key();
    if (n.rfind("vppsm.weight.", 0) == 0 || n.rfind("vppsm.o2m_weight.", 0) == 0 ||
        n.rfind("vppsm.o2m_head.", 0) == 0) {
      watched.emplace_back(n, p.value());
    }
  }
  ASSERT_GE(watched.size(), 4u);
  std::vector<torch::Tensor> start;
  for (const auto& w : watched) start.push_back(w.second.detach().clone());
  torch::optim::Adam opt(task.model().parameters(), torch::optim::AdamOptions(1e-3));
  for (int step = 0; step < 3; ++step) {
    opt.zero_grad();
    forward_single(task, {{0}, 0}).total.backward();
    if (step == 0) {
      for (const auto& [n, p] : watched) {
        ASSERT_TRUE(p.grad().defined()) << n;
        EXPECT_GT(p.grad().abs().sum().item<double>(), 0.0) << n;
      }
    }
    opt.step();
  }
  for (size_t i = 0; i < watched.size(); ++i) {
    EXPECT_GT((watched[i].second.detach() - start[i]).abs().max().item<double>(), 0.0)
        << watched[i].first;
  }
}

TEST(MapTask, RealStepsChangeParametersAndLowerTheLoss) {
  const ExperimentConfig cfg = tiny_config();
  MapTask task(cfg, torch::kCPU);
  DistEnv env;
  Distributed single(env, std::chrono::seconds(10));
  torch::optim::Adam opt(task.model().parameters(), torch::optim::AdamOptions(1e-3));
  const auto before = snapshot(task.model());
  std::vector<double> losses;
  // Repeated steps on one sample: the loss of that sample must come down
  // (compared over the last steps, as the matching may switch early on).
  for (int step = 0; step < 8; ++step) {
    LossTerms t = forward_single(task, {{0}, 0});
    ASSERT_TRUE(t.total.defined());
    const double v = t.total.item<double>();
    ASSERT_TRUE(std::isfinite(v)) << "step " << step;
    bool has_cls = false;
    for (const auto& [name, term] : t.terms) {
      EXPECT_TRUE(std::isfinite(term.item<double>())) << name;
      has_cls |= name == "loss_cls";
    }
    EXPECT_TRUE(has_cls);
    losses.push_back(v);
    opt.zero_grad();
    t.total.backward();
    opt.step();
  }
  EXPECT_LT(*std::min_element(losses.end() - 3, losses.end()), 0.9 * losses.front())
      << "losses: " << losses.front() << " ... " << losses.back();
  const auto after = snapshot(task.model());
  double changed = 0;
  for (size_t i = 0; i < before.size(); ++i)
    changed += (after[i] - before[i]).abs().sum().item<double>();
  EXPECT_GT(changed, 0.0);
}

TEST(MapTask, EvaluateScoresTheValSplitAndWritesResults) {
  const ExperimentConfig cfg = tiny_config();
  MapTaskOptions mo;
  mo.results_dir = test::make_temp_dir("map_task_results");
  mo.config_hash = "abc";
  MapTask task(cfg, torch::kCPU, mo);
  DistEnv env;
  Distributed single(env, std::chrono::seconds(10));
  const nlohmann::json j = task.evaluate(single);
  ASSERT_TRUE(j.contains("mAP"));
  const double m = j["mAP"].get<double>();
  EXPECT_GE(m, 0.0);
  EXPECT_LE(m, 1.0);
  for (const auto& c : cfg.data.classes) EXPECT_TRUE(j["AP"].contains(c)) << c;
  EXPECT_GT(j["fps"].get<double>(), 0.0);
  auto val = data::make_dataset(cfg.data, cfg.data.val_split);
  EXPECT_EQ(j["num_samples"].get<int64_t>(), static_cast<int64_t>(val->size()));
  const auto rf =
      eval::read_results_file(mo.results_dir + "/results_latest.json", cfg.data.classes);
  EXPECT_EQ(rf.tokens.size(), val->size());
  EXPECT_EQ(rf.meta["config_hash"], "abc");
  EXPECT_EQ(rf.tokens.at(0), val->sample(0).current.token);
}

TEST(Inference, PredictSamplesNeedsNeitherGtNorLidar) {
  // With depth targets configured, a sample without a LiDAR sweep or GT
  // (raw inputs) still predicts: only the sensor inputs are collated.
  const ExperimentConfig cfg = tiny_config({"data.depth=true"});
  auto val = data::make_dataset(cfg.data, cfg.data.val_split);
  data::Sample s = val->sample(0);
  s.current.lidar_path = "/nonexistent/sweep.pcd.bin";
  for (data::FrameInfo& h : s.history) h.lidar_path = s.current.lidar_path;
  s.gt.clear();
  torch::manual_seed(0);
  auto model = models::build_model(cfg.model, data::model_data_spec(cfg.data));
  predict::SplitPredictions p;
  predict::predict_samples(model, {s}, {0}, cfg.data, torch::kCPU, p);
  ASSERT_EQ(p.tokens, std::vector<std::string>{s.current.token});
  // decode keeps the top min(50, queries x classes) = 8 x 3.
  EXPECT_EQ(p.preds[0].size(), 24u);
  EXPECT_TRUE(p.gts[0].empty());
  EXPECT_GT(p.forward_seconds, 0.0);
  EXPECT_TRUE(model->is_training());  // the mode is restored
}

}  // namespace
}  // namespace dtcl::train
