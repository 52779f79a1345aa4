// The step normaliser: one optimiser step over the same four samples gives
// one gradient whether they come as batch 4 x accumulate 1, batch 1 x
// accumulate 4 or 2 processes x batch 2 (each process's gradient averaged, as
// the all-reduce does), because every term is divided by counts of the whole
// step (MapTR's positives of the batch, reduce_mean over processes).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "models/history_unroll.h"
#include "synth/synth_dataset.h"
#include "synth_test_options.h"
#include "test_paths.h"
#include "train/map_task.h"

namespace dtcl::train {
namespace {

const std::string& world() { return test::synth_world("step_norm_ds", 4, 3, 3); }

// MapTR's terms (one-to-one and one-to-many detection) on a frozen-BN tiny
// model with nothing random: no dropout, jitter or GridMask. The fast paths
// (the training-time BN fold through channels-last convolutions, the tiled
// attention) pick kernels by batch size, which rounds batch 4 and batch 1
// differently at ~1e-5; the normaliser is checked on the plain formulas.
ExperimentConfig config(int batch) {
  return load_experiment(
             world() + "/config.yaml",
             {"data.batch_size=" + std::to_string(batch), "model.num_queries=8",
              "data.image_scale=0.25", "model.embed_dims=32", "model.backbone.norm_eval=true",
              "model.vppsm.enabled=false", "loss.vppsm.enabled=false", "loss.aifcl.enabled=false",
              "loss.mcl.enabled=false", "model.contrastive_dims=0", "data.history_frames=0",
              "data.rasters=false", "model.hybrid.num_queries=6", "loss.one2many.enabled=true",
              "loss.one2many.repeats=2", "data.filter_empty_gt=false",
              "model.backbone.fold_frozen_batchnorm=false",
              "model.decoder.memory_efficient_attention=false"})
      .config;
}

std::vector<torch::Tensor> grads(torch::nn::Module& m) {
  std::vector<torch::Tensor> g;
  for (const auto& p : m.parameters()) {
    g.push_back(p.grad().defined() ? p.grad().detach().clone() : torch::zeros_like(p));
  }
  return g;
}

// One process's share of a step: its micro-batches (sample lists), with the
// counts of every process (`global`) and the world size.
struct Share {
  std::vector<std::vector<int64_t>> micro;
};

std::vector<torch::Tensor> step_gradient(int batch, const std::vector<Share>& shares,
                                         double* total) {
  const ExperimentConfig cfg = config(batch);
  std::vector<std::unique_ptr<MapTask>> tasks;
  std::vector<std::vector<double>> locals;
  std::vector<double> global;
  for (const auto& sh : shares) {
    torch::manual_seed(0);
    tasks.push_back(std::make_unique<MapTask>(cfg, torch::kCPU));
    tasks.back()->model().train();
    tasks.back()->begin_step();
    std::vector<double> local;
    for (const auto& idx : sh.micro) {
      const auto c = tasks.back()->load({idx, 0});
      if (local.empty()) local.assign(c.size(), 0.0);
      for (size_t k = 0; k < c.size(); ++k) local[k] += c[k];
    }
    if (global.empty()) global.assign(local.size(), 0.0);
    for (size_t k = 0; k < local.size(); ++k) global[k] += local[k];
    locals.push_back(local);
  }
  const int world = static_cast<int>(shares.size());
  std::vector<torch::Tensor> sum;
  *total = 0;
  for (size_t r = 0; r < shares.size(); ++r) {
    const StepCounts counts{locals[r], global, world};
    for (size_t m = 0; m < shares[r].micro.size(); ++m) {
      LossTerms t = tasks[r]->forward_loss(m, counts);
      *total += t.total.item<double>() / world;  // the logged step loss: mean over processes
      t.total.backward();
    }
    auto g = grads(tasks[r]->model());
    if (sum.empty()) {
      sum = g;
    } else {
      for (size_t k = 0; k < g.size(); ++k) sum[k] += g[k];
    }
  }
  for (auto& g : sum) g /= world;  // the gradient all-reduce averages
  return sum;
}

double relative_difference(const std::vector<torch::Tensor>& a,
                           const std::vector<torch::Tensor>& b) {
  double d = 0, n = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    d += (a[k] - b[k]).pow(2).sum().item<double>();
    n += b[k].pow(2).sum().item<double>();
  }
  return std::sqrt(d / n);
}

TEST(StepNormalisation, BatchAccumulationAndProcessesGiveOneGradient) {
  double t4 = 0, t1 = 0, t2 = 0;
  const auto g4 = step_gradient(4, {Share{{{0, 1, 2, 3}}}}, &t4);
  const auto g1 = step_gradient(1, {Share{{{0}, {1}, {2}, {3}}}}, &t1);
  const auto g2 = step_gradient(2, {Share{{{0, 1}}}, Share{{{2, 3}}}}, &t2);
  double norm = 0;
  for (const auto& g : g4) norm += g.pow(2).sum().item<double>();
  ASSERT_GT(norm, 0.0);
  EXPECT_LT(relative_difference(g1, g4), 1e-6);
  EXPECT_LT(relative_difference(g2, g4), 1e-6);
  EXPECT_NEAR(t1, t4, 1e-6 * t4);
  EXPECT_NEAR(t2, t4, 1e-6 * t4);
}

// The counts come from the targets alone and equal what the matching then
// assigns: min(Q, G) pairs per sample, min(Q', repeats · G) one-to-many.
TEST(StepNormalisation, CountsEqualTheMatchedPairs) {
  const ExperimentConfig cfg = config(2);
  torch::manual_seed(0);
  MapTask task(cfg, torch::kCPU);
  task.begin_step();
  const auto c = losses::NormaliserCounts::from_vector(task.load({{0, 1}, 0}));
  EXPECT_DOUBLE_EQ(c.samples, 2.0);
  const auto pred = models::forward_with_history(task.mapper(), task.batch(), nullptr);
  const auto out = task.criterion()(pred, {}, task.batch());
  double o2o = 0, o2m = 0;
  for (const auto& m : out.matches.back()) o2o += static_cast<double>(m.size());
  for (const auto& m : out.o2m_matches.back()) o2m += static_cast<double>(m.size());
  ASSERT_GT(o2o, 0.0);
  EXPECT_DOUBLE_EQ(c.num_pos, o2o);
  EXPECT_DOUBLE_EQ(c.num_pos_o2m, o2m);
  EXPECT_DOUBLE_EQ(out.norm.num_pos, o2o);
}

}  // namespace
}  // namespace dtcl::train
