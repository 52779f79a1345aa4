// Scheduler values, parameter groups, global-norm clipping, and the non-finite
// guard, each against hand-derived values.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "test_paths.h"
#include "train/grad_clip.h"
#include "train/lr_schedule.h"
#include "train/optimizer.h"

namespace dtcl::train {
namespace {

ScheduleConfig sched(bool by_epoch) {
  ScheduleConfig c;
  c.warmup_iters = 10;
  c.warmup_ratio = 0.25;
  c.min_lr_ratio = 0.1;
  c.by_epoch = by_epoch;
  return c;
}

// 5 iterations per epoch, 4 epochs, warm-up 10 iterations from 0.25, floor 0.1.
TEST(LrSchedule, ByEpochHandDerived) {
  LrSchedule s(sched(true), 5, 4);
  EXPECT_EQ(s.total_iters(), 20);
  // iter 0: cosine 1, warm-up 1 - 1 * 0.75.
  EXPECT_NEAR(s.factor(0), 0.25, 1e-12);
  // iter 4: still epoch 0 (cosine 1); warm-up 1 - 0.6 * 0.75 = 0.55.
  EXPECT_NEAR(s.factor(4), 0.55, 1e-12);
  // iter 5: epoch 1, cos(pi/4); warm-up 1 - 0.5 * 0.75 = 0.625.
  const double c1 = 0.1 + 0.9 * 0.5 * (1 + std::sqrt(0.5));
  EXPECT_NEAR(s.factor(5), c1 * 0.625, 1e-12);
  // iter 10: epoch 2, cos(pi/2) = 0, warm-up over.
  EXPECT_NEAR(s.factor(10), 0.55, 1e-12);
  EXPECT_NEAR(s.factor(14), 0.55, 1e-12);  // constant inside the epoch
  // iter 19: epoch 3, cos(3 pi/4).
  EXPECT_NEAR(s.factor(19), 0.1 + 0.45 * (1 - std::sqrt(0.5)), 1e-12);
}

TEST(LrSchedule, ByIterationHandDerived) {
  LrSchedule s(sched(false), 5, 4);
  EXPECT_NEAR(s.factor(10), 0.55, 1e-12);  // half-way: cos(pi/2)
  const double c = 0.1 + 0.45 * (1 + std::cos(std::acos(-1.0) * 14 / 20));
  EXPECT_NEAR(s.factor(14), c, 1e-12);
  EXPECT_NEAR(s.factor(20), 0.1, 1e-12);  // floor at the end
  EXPECT_LT(s.factor(14), s.factor(13));  // decreases every iteration
}

TEST(LrSchedule, NoWarmupStartsAtOne) {
  ScheduleConfig c = sched(true);
  c.warmup_iters = 0;
  LrSchedule s(c, 3, 2);
  EXPECT_DOUBLE_EQ(s.factor(0), 1.0);
  EXPECT_NEAR(s.factor(3), 0.55, 1e-12);
}

TEST(LrSchedule, EmptyEpochIsAConfigError) {
  DTCL_EXPECT_THROW_WITH(LrSchedule(sched(true), 0, 4),
                         "train: an epoch has no optimiser step (fewer samples than one "
                         "effective batch)");
}

struct Net : torch::nn::Module {
  Net() {
    backbone = register_module("backbone", torch::nn::Linear(3, 4));
    norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({4})));
    head = register_module("head", torch::nn::Linear(4, 2));
    query_embed = register_parameter("query_embed", torch::zeros({5, 4}));
  }
  torch::nn::Linear backbone{nullptr}, head{nullptr};
  torch::nn::LayerNorm norm{nullptr};
  torch::Tensor query_embed;
};

TEST(ParamGroups, BackboneMultiplierAndNoDecay) {
  Net net;
  OptimizerConfig c;
  c.lr = 1e-3;
  c.weight_decay = 0.05;
  c.backbone_lr_mult = 0.1;
  c.no_decay_norm = true;
  c.no_decay_bias = true;
  c.no_decay_embedding = true;
  const auto groups = make_param_groups(net, c, 2e-3);
  ASSERT_EQ(groups.size(), 4u);
  EXPECT_EQ(groups[0].name, "decay");
  EXPECT_EQ(groups[0].param_names, (std::vector<std::string>{"head.weight"}));
  EXPECT_DOUBLE_EQ(groups[0].base_lr, 2e-3);
  EXPECT_DOUBLE_EQ(groups[0].weight_decay, 0.05);
  EXPECT_EQ(groups[1].name, "no_decay");
  EXPECT_EQ(groups[1].param_names,
            (std::vector<std::string>{"query_embed", "norm.weight", "norm.bias", "head.bias"}));
  EXPECT_DOUBLE_EQ(groups[1].weight_decay, 0.0);
  EXPECT_EQ(groups[2].param_names, (std::vector<std::string>{"backbone.weight"}));
  EXPECT_DOUBLE_EQ(groups[2].base_lr, 2e-4);
  EXPECT_EQ(groups[3].param_names, (std::vector<std::string>{"backbone.bias"}));

  auto opt = build_adamw(groups, c);
  set_group_lrs(*opt, groups, 0.5);
  EXPECT_DOUBLE_EQ(static_cast<torch::optim::AdamWOptions&>(opt->param_groups()[2].options()).lr(),
                   1e-4);
  EXPECT_DOUBLE_EQ(
      static_cast<torch::optim::AdamWOptions&>(opt->param_groups()[1].options()).weight_decay(),
      0.0);
}

TEST(ParamGroups, EveryParameterDecaysByDefaultAsMmcv) {
  // mmcv's DefaultOptimizerConstructor without paramwise_cfg decays biases
  // and norms too.
  const OptimizerConfig d;
  EXPECT_FALSE(is_no_decay("decoder.layers.0.bias", 1, d));
  EXPECT_FALSE(is_no_decay("neck.bn1.weight", 4, d));
  EXPECT_FALSE(is_no_decay("query_embed", 2, d));
  Net net;
  const auto groups = make_param_groups(net, d, 1e-3);
  size_t decayed = 0;
  for (const auto& g : groups)
    if (g.weight_decay > 0) decayed += g.param_names.size();
  EXPECT_EQ(decayed, net.parameters().size());
}

TEST(ParamGroups, EmbeddingsDecayUnlessConfigured) {
  OptimizerConfig c;
  c.no_decay_norm = true;
  c.no_decay_bias = true;
  EXPECT_FALSE(is_no_decay("query_embed", 2, c));
  EXPECT_TRUE(is_no_decay("decoder.layers.0.bias", 1, c));
  EXPECT_TRUE(is_no_decay("neck.bn1.weight", 4, c));
  EXPECT_FALSE(is_no_decay("neck.conv.weight", 4, c));
  c.no_decay_embedding = true;
  EXPECT_TRUE(is_no_decay("query_embed", 2, c));
  EXPECT_TRUE(is_no_decay("pos_embedding.weight", 2, c));
}

TEST(GradClip, GlobalNormHandDerived) {
  auto a = torch::zeros({2}, torch::requires_grad());
  auto b = torch::zeros({1}, torch::requires_grad());
  a.mutable_grad() = torch::tensor({3.0f, 4.0f});
  b.mutable_grad() = torch::tensor({12.0f});
  // ||(3, 4, 12)|| = 13; clipping to 6.5 halves every gradient.
  EXPECT_NEAR(clip_grad_global_norm({a, b}, 6.5), 13.0, 1e-9);
  EXPECT_NEAR(a.grad()[0].item<double>(), 1.5, 1e-5);
  EXPECT_NEAR(a.grad()[1].item<double>(), 2.0, 1e-5);
  EXPECT_NEAR(b.grad()[0].item<double>(), 6.0, 1e-5);
  // Under the limit: untouched.
  EXPECT_NEAR(clip_grad_global_norm({a, b}, 20.0), 6.5, 1e-5);
  EXPECT_NEAR(b.grad()[0].item<double>(), 6.0, 1e-5);
  // Off: norm reported, nothing changes.
  EXPECT_NEAR(clip_grad_global_norm({a, b}, 0.0), 6.5, 1e-5);
}

TEST(GradClip, MissingGradientsAreIgnored) {
  auto a = torch::zeros({2}, torch::requires_grad());
  EXPECT_DOUBLE_EQ(grad_global_norm({a}), 0.0);
}

TEST(GradClip, GlobalNormMatchesADoubleNormOfEveryLayout) {
  // Float gradients of several sizes, a transposed one, a double one: the
  // norm over all of them as one double sum; then one non-finite value.
  torch::manual_seed(5);
  std::vector<torch::Tensor> ps;
  double want_sq = 0;
  for (const int64_t n : {1, 3, 4, 7, 1001}) {
    auto p = torch::zeros({n}, torch::requires_grad());
    p.mutable_grad() = torch::randn({n}) * 3.0;
    ps.push_back(p);
  }
  auto t = torch::zeros({5, 3}, torch::requires_grad());
  t.mutable_grad() = torch::randn({3, 5}).t();
  ps.push_back(t);
  auto d = torch::zeros({4}, torch::dtype(torch::kFloat64).requires_grad(true));
  d.mutable_grad() = torch::randn({4}, torch::kFloat64);
  ps.push_back(d);
  for (const auto& p : ps) want_sq += p.grad().to(torch::kFloat64).pow(2).sum().item<double>();
  const double got = grad_global_norm(ps);
  EXPECT_NEAR(got, std::sqrt(want_sq), 1e-12 * std::sqrt(want_sq));
  EXPECT_GT(got, 1.0);
  ps[1].mutable_grad()[2] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(std::isfinite(grad_global_norm(ps)));
}

TEST(NonFiniteGuard, SkipsAndStopsAfterPatience) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  NonFiniteGuard g(3);
  EXPECT_TRUE(g.check(0, {{"loss_cls", 1.0}, {"loss_pts", 2.0}}));
  EXPECT_FALSE(g.check(1, {{"loss_cls", 1.0}, {"loss_pts", nan}}));
  EXPECT_FALSE(g.check(2, {{"loss_cls", inf}}));
  EXPECT_EQ(g.consecutive(), 2);
  EXPECT_TRUE(g.check(3, {{"loss_cls", 1.0}}));  // a finite step resets the count
  EXPECT_EQ(g.consecutive(), 0);
  EXPECT_FALSE(g.check(4, {{"loss_dir", nan}}));
  EXPECT_FALSE(g.check(5, {{"loss_dir", nan}}));
  DTCL_EXPECT_THROW_WITH(g.check(6, {{"loss_cls", 0.5}, {"loss_mo", nan}}),
                         "train: 3 non-finite steps in a row (last: loss_mo); stopping — lower "
                         "the lr, enable clipping or check the data");
}

}  // namespace
}  // namespace dtcl::train
