#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "losses/criterion.h"
#include "test_paths.h"

namespace dtcl::losses {
namespace {

constexpr int64_t kL = 2, kQ = 3, kC = 3, kP = 3, kH = 4, kW = 4;

CriterionOptions small_options() {
  CriterionOptions o;
  o.range = PointRange{-15, -30, 15, 30};
  o.num_classes = kC;
  o.loss.mcl.resolution = 3.0;  // 20 × 10 cells cover 60 m × 30 m
  o.loss.mcl.canvas = {20, 10};
  o.loss.mcl.sigma = 2.0;
  return o;
}

data::MapTargets targets(bool empty = false) {
  data::MapTargets t;
  const auto line = at::tensor({0.f, 0.f, 3.f, 6.f, 6.f, 12.f}).reshape({kP, 2});
  t.labels = {empty ? at::zeros({0}, at::kLong) : at::tensor({int64_t{1}})};
  t.points = {empty ? at::zeros({0, 2, kP, 2}) : at::stack({line, line.flip(0)}).unsqueeze(0)};
  auto sem = at::zeros({1, kH, kW}, at::kLong);
  sem[0][1] = 2;
  t.semantic_mask = sem;
  auto inst = at::zeros({3, kH, kW}, at::kByte);
  inst[1][1] = 1;
  inst[2][3] = 1;
  t.instance_masks = {inst};
  return t;
}

data::Batch batch(bool empty = false) {
  data::Batch b;
  b.current.targets = targets(empty);
  b.history.resize(1);
  b.history[0].targets = targets(empty);
  b.history2current_se2 = at::eye(3).reshape({1, 1, 3, 3});
  return b;
}

// Deterministic predictions; query 1 of the last layer sits near the GT.
models::MapPredictions predictions(uint64_t seed) {
  at::manual_seed(seed);
  models::MapPredictions p;
  p.cls_logits = at::randn({kL, 1, kQ, kC});
  p.cls_logits[kL - 1][0][1][1] = 3.0;
  auto pts = at::rand({kL, 1, kQ, kP, 2});
  const auto gt = at::tensor({15.f, 30.f, 18.f, 36.f, 21.f, 42.f}).reshape({kP, 2}) /
                  at::tensor({30.f, 60.f});
  pts[kL - 1][0][1] = gt + 0.01;
  p.points = pts.requires_grad_();
  p.cls_logits.requires_grad_();
  p.embeddings = at::randn({1, kQ, 8}).requires_grad_();
  p.instance_maps = at::randn({1, 5, kH, kW}).requires_grad_();
  p.semantic_logits = at::randn({1, kC + 1, kH, kW}).requires_grad_();
  return p;
}

std::vector<std::string> names(const LossTerms& t) {
  std::vector<std::string> n;
  t.for_each([&](const std::string& k, const at::Tensor&) { n.push_back(k); });
  return n;
}

TEST(Criterion, AssemblesEveryTermAndTheirSum) {
  Criterion crit(small_options());
  const auto pred = predictions(1);
  const auto hist = predictions(2);
  const auto t = crit(pred, &hist, batch());
  EXPECT_EQ(names(t), (std::vector<std::string>{"d0.loss_cls", "d0.loss_pts", "d0.loss_dir",
                                                "loss_cls", "loss_pts", "loss_dir", "loss_ins_var",
                                                "loss_ins_dist", "loss_seg", "loss_cst", "loss_mo"}));
  double sum = 0;
  t.for_each([&](const std::string&, const at::Tensor& v) { sum += v.item<double>(); });
  EXPECT_NEAR(t.total.item<double>(), sum, 1e-5);
  EXPECT_DOUBLE_EQ(t.num_pos, 1.0);
  ASSERT_EQ(t.matches.size(), static_cast<size_t>(kL));
  EXPECT_EQ(t.matches.back()[0].pred_idx.item<int64_t>(), 1);
  EXPECT_EQ(t.matches.back()[0].ordering.item<int64_t>(), 0);
  t.total.backward();
  EXPECT_GT(pred.points.grad().abs().sum().item<double>(), 0.0);
  EXPECT_GT(pred.instance_maps.grad().abs().sum().item<double>(), 0.0);
}

TEST(Criterion, WithoutHistoryAifclAndMclAreAbsent) {
  Criterion crit(small_options());
  const auto n = names(crit(predictions(1), nullptr, batch()));
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_cst"), 0);
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_mo"), 0);
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_cls"), 1);
}

TEST(Criterion, LayerWeightsFirstLayerDirAndNumPosHook) {
  const auto pred = predictions(1);
  const auto base = Criterion(small_options())(pred, nullptr, batch());
  auto o = small_options();
  o.loss.layer_weights = {0.1, 1.0};
  o.loss.first_layer_dir = false;
  o.reduce_num_pos = [](double n) { return 4 * n; };  // as if 4 processes' mean
  const auto w = Criterion(o)(pred, nullptr, batch());
  EXPECT_DOUBLE_EQ(w.num_pos, 4.0);
  EXPECT_NEAR(w.layers[0].cls.item<double>(), 0.1 * base.layers[0].cls.item<double>() / 4, 1e-6);
  EXPECT_NEAR(w.layers[1].pts.item<double>(), base.layers[1].pts.item<double>() / 4, 1e-6);
  EXPECT_DOUBLE_EQ(w.layers[0].dir.item<double>(), 0.0);
  o.loss.layer_weights = {1.0, 1.0, 1.0};
  DTCL_EXPECT_THROW_WITH((void)Criterion(o)(pred, nullptr, batch()),
                         "loss.layer_weights: expected 2 weights (one per decoder layer), got 3");
}

TEST(Criterion, OneToManyBranchUsesRepeatedGt) {
  auto pred = predictions(1);
  pred.o2m_cls_logits = at::zeros({kL, 1, 4, kC});
  pred.o2m_points = at::rand({kL, 1, 4, kP, 2});
  auto o = small_options();
  o.loss.one2many.repeats = 3;
  const auto t = Criterion(o)(pred, nullptr, batch());
  ASSERT_EQ(t.o2m_layers.size(), static_cast<size_t>(kL));
  const auto n = names(t);
  EXPECT_EQ(std::count(n.begin(), n.end(), "o2m.loss_pts"), 1);
  EXPECT_EQ(std::count(n.begin(), n.end(), "o2m.d0.loss_cls"), 1);
  o.loss.one2many.enabled = false;
  EXPECT_TRUE(Criterion(o)(pred, nullptr, batch()).o2m_layers.empty());
}

TEST(Criterion, EmptyGtAllBackgroundIsFinite) {
  Criterion crit(small_options());
  const auto pred = predictions(3);
  const auto hist = predictions(4);
  const auto t = crit(pred, &hist, batch(/*empty=*/true));
  EXPECT_TRUE(std::isfinite(t.total.item<double>()));
  EXPECT_DOUBLE_EQ(t.layers.back().pts.item<double>(), 0.0);
  EXPECT_DOUBLE_EQ(t.cst.item<double>(), 0.0);  // no matched v
  t.total.backward();
}

TEST(Criterion, NonFiniteTermIsNamed) {
  Criterion crit(small_options());
  auto pred = predictions(1);
  pred.semantic_logits = at::full({1, kC + 1, kH, kW}, std::numeric_limits<float>::quiet_NaN());
  DTCL_EXPECT_THROW_CONTAINS(crit(pred, nullptr, batch()), "loss_seg: non-finite loss value ");
}

TEST(Criterion, ConfigCrossChecks) {
  auto o = small_options();
  o.loss.mcl.canvas = {200, 100};
  DTCL_EXPECT_THROW_WITH(Criterion{o},
                         "loss.mcl.canvas: expected [20, 10] to cover the range at 3 m, got [200, 100]");
  o = small_options();
  o.loss.vppsm.seg_class_weights = {1, 3};
  DTCL_EXPECT_THROW_WITH(Criterion{o},
                         "loss.vppsm.seg_class_weights: expected 4 weights (background first), got 2");
}

}  // namespace
}  // namespace dtcl::losses
