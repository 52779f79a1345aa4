#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "losses/criterion.h"
#include "losses/vppsm_loss.h"
#include "test_paths.h"

namespace dtcl::losses {
namespace {

constexpr int64_t kL = 2, kQ = 3, kC = 3, kP = 3, kH = 4, kW = 4;

CriterionOptions small_options() {
  CriterionOptions o;
  o.range = Range2d{-15, -30, 15, 30};
  o.num_classes = kC;
  o.loss.mcl.resolution = 3.0;  // 20 × 10 cells cover 60 m × 30 m
  o.loss.mcl.canvas = {20, 10};
  o.loss.mcl.sigma = 2.0;
  return o;
}

// The same without the terms that read history frames (AIFCL, MCL).
CriterionOptions current_only_options() {
  auto o = small_options();
  o.loss.aifcl.enabled = false;
  o.loss.mcl.enabled = false;
  return o;
}

const std::vector<models::MapPredictions> kNoHistory;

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
  const auto gt =
      at::tensor({15.f, 30.f, 18.f, 36.f, 21.f, 42.f}).reshape({kP, 2}) / at::tensor({30.f, 60.f});
  pts[kL - 1][0][1] = gt + 0.01;
  p.points = pts.requires_grad_();
  p.cls_logits.requires_grad_();
  p.embeddings = at::randn({1, kQ, 8}).requires_grad_();
  p.instance_maps = at::randn({1, 5, kH, kW}).requires_grad_();
  p.semantic_logits = at::randn({1, kC + 1, kH, kW}).requires_grad_();
  return p;
}

std::vector<std::string> names(const CriterionOutput& t) { return t.losses.names(); }

double term(const CriterionOutput& t, const std::string& name) {
  return t.losses.at(name).item<double>();
}

TEST(Criterion, AssemblesEveryTermAndTheirSum) {
  Criterion crit(small_options());
  const auto pred = predictions(1);
  const auto hist = predictions(2);
  const auto t = crit(pred, {hist}, batch());
  EXPECT_EQ(crit.sections(),
            (std::vector<std::string>{"loss", "loss.vppsm", "loss.aifcl", "loss.mcl"}));
  EXPECT_EQ(names(t),
            (std::vector<std::string>{"d0.loss_cls", "d0.loss_pts", "d0.loss_dir", "loss_cls",
                                      "loss_pts", "loss_dir", "loss_ins_var", "loss_ins_dist",
                                      "loss_vppsm_seg", "loss_cst", "loss_mo"}));
  double sum = 0;
  for (const auto& [name, v] : t.losses.terms) sum += v.item<double>();
  EXPECT_NEAR(t.losses.total.item<double>(), sum, 1e-5);
  EXPECT_DOUBLE_EQ(t.norm.num_pos, 1.0);
  ASSERT_EQ(t.matches.size(), static_cast<size_t>(kL));
  EXPECT_EQ(t.matches.back()[0].pred_idx.item<int64_t>(), 1);
  EXPECT_EQ(t.matches.back()[0].ordering.item<int64_t>(), 0);
  t.losses.total.backward();
  EXPECT_GT(pred.points.grad().abs().sum().item<double>(), 0.0);
  EXPECT_GT(pred.instance_maps.grad().abs().sum().item<double>(), 0.0);
}

TEST(Criterion, HistoryTermsNeedHistoryFramesAndOffTermsAreAbsent) {
  // AIFCL on and no history frame forwarded: an error naming the term, not
  // a silently smaller loss.
  DTCL_EXPECT_THROW_WITH((void)Criterion(small_options())(predictions(1), kNoHistory, batch()),
                         "loss.aifcl: is on but the step forwarded no history frame "
                         "(data.history_frames)");
  auto o = small_options();
  o.loss.aifcl.enabled = false;
  DTCL_EXPECT_THROW_CONTAINS((void)Criterion(o)(predictions(1), kNoHistory, batch()),
                             "loss.mcl: is on but the step forwarded no history frame");
  Criterion crit(current_only_options());
  const auto n = names(crit(predictions(1), kNoHistory, batch()));
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_cst"), 0);
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_mo"), 0);
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_cls"), 1);
}

TEST(Criterion, LayerWeightsFirstLayerDirAndNumPosHook) {
  const auto pred = predictions(1);
  const auto base = Criterion(current_only_options())(pred, kNoHistory, batch());
  auto o = current_only_options();
  o.loss.layer_weights = {0.1, 1.0};
  o.loss.first_layer_dir = false;
  // As if the step's positives, averaged over processes, were 4.
  StepNormalisers norm;
  norm.num_pos = 4.0;
  const auto w = Criterion(o)(pred, kNoHistory, batch(), norm);
  EXPECT_DOUBLE_EQ(w.norm.num_pos, 4.0);
  EXPECT_NEAR(term(w, "d0.loss_cls"), 0.1 * term(base, "d0.loss_cls") / 4, 1e-6);
  EXPECT_NEAR(term(w, "loss_pts"), term(base, "loss_pts") / 4, 1e-6);
  EXPECT_DOUBLE_EQ(term(w, "d0.loss_dir"), 0.0);
  o.loss.layer_weights = {1.0, 1.0, 1.0};
  DTCL_EXPECT_THROW_WITH((void)Criterion(o)(pred, kNoHistory, batch()),
                         "loss.layer_weights: expected 2 weights (one per decoder layer), got 3");
}

TEST(Criterion, OneToManyBranchUsesRepeatedGt) {
  auto pred = predictions(1);
  pred.o2m_cls_logits = at::zeros({kL, 1, 4, kC});
  pred.o2m_points = at::rand({kL, 1, 4, kP, 2});
  auto o = current_only_options();
  o.loss.one2many.enabled = true;
  o.loss.one2many.repeats = 3;
  const auto t = Criterion(o)(pred, kNoHistory, batch());
  ASSERT_EQ(t.o2m_matches.size(), static_cast<size_t>(kL));
  const auto n = names(t);
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_pts_one2many"), 1);
  EXPECT_EQ(std::count(n.begin(), n.end(), "d0.loss_cls_one2many"), 1);
  o.loss.one2many.enabled = false;
  EXPECT_TRUE(Criterion(o)(pred, kNoHistory, batch()).o2m_matches.empty());
  // On, but the forward made no one-to-many predictions: named, not skipped.
  o.loss.one2many.enabled = true;
  DTCL_EXPECT_THROW_CONTAINS((void)Criterion(o)(predictions(1), kNoHistory, batch()),
                             "loss.one2many: the forward produced no one-to-many predictions");
}

TEST(Criterion, EmptyGtAllBackgroundIsFinite) {
  Criterion crit(small_options());
  const auto pred = predictions(3);
  const auto hist = predictions(4);
  const auto t = crit(pred, {hist}, batch(/*empty=*/true));
  EXPECT_TRUE(std::isfinite(t.losses.total.item<double>()));
  EXPECT_DOUBLE_EQ(term(t, "loss_pts"), 0.0);
  EXPECT_DOUBLE_EQ(term(t, "loss_cst"), 0.0);  // no matched v
  t.losses.total.backward();
}

TEST(Criterion, NonFiniteTermStaysInTheTermsAndTheTotal) {
  // The trainer's guard names the term; the criterion neither throws nor
  // reads the values (no device sync per term).
  Criterion crit(current_only_options());
  auto pred = predictions(1);
  pred.semantic_logits = at::full({1, kC + 1, kH, kW}, std::numeric_limits<float>::quiet_NaN());
  const auto t = crit(pred, kNoHistory, batch());
  EXPECT_TRUE(std::isnan(t.losses.total.item<double>()));
  EXPECT_TRUE(std::isnan(term(t, "loss_vppsm_seg")));
  EXPECT_TRUE(std::isfinite(term(t, "loss_cls")));
  EXPECT_TRUE(std::isfinite(crit(predictions(1), kNoHistory, batch()).losses.total.item<double>()));
}

// H_w's output is what top-k reads; the instance loss on it is its only
// gradient. With the weighted maps the term is the mean of the loss on the
// raw and on the weighted maps.
TEST(Criterion, InstanceLossCoversWeightedAndOneToManyMaps) {
  auto o = current_only_options();
  const auto base = Criterion(o)(predictions(1), kNoHistory, batch());
  auto pred = predictions(1);
  pred.weighted_instance_maps = (pred.instance_maps.detach() * 2.0).requires_grad_();
  const auto t = Criterion(o)(pred, kNoHistory, batch());
  const auto& tg = batch().current.targets.instance_masks;
  const auto dw = discriminative_loss(pred.weighted_instance_maps, tg, 0.5, 3.0);
  EXPECT_NEAR(term(t, "loss_ins_var"), 0.5 * (term(base, "loss_ins_var") + dw.var.item<double>()),
              1e-6);
  EXPECT_NEAR(term(t, "loss_ins_dist"),
              0.5 * (term(base, "loss_ins_dist") + 0.1 * dw.dist.item<double>()), 1e-6);
  t.losses.total.backward();
  EXPECT_GT(pred.weighted_instance_maps.grad().abs().sum().item<double>(), 0.0);

  // One-to-many maps: the same loss, times the one-to-many weight.
  auto p2 = predictions(1);
  p2.o2m_cls_logits = at::zeros({kL, 1, 4, kC});
  p2.o2m_points = at::rand({kL, 1, 4, kP, 2});
  p2.o2m_instance_maps = at::randn({1, 6, kH, kW}).requires_grad_();
  o.loss.one2many.enabled = true;
  o.loss.one2many.weight = 0.5;
  const auto t2 = Criterion(o)(p2, kNoHistory, batch());
  const auto d2 = discriminative_loss(p2.o2m_instance_maps, tg, 0.5, 3.0);
  EXPECT_NEAR(term(t2, "loss_ins_var_one2many"), 0.5 * d2.var.item<double>(), 1e-6);
  EXPECT_NEAR(term(t2, "loss_ins_dist_one2many"), 0.5 * 0.1 * d2.dist.item<double>(), 1e-6);
  const auto n = names(t2);
  EXPECT_EQ(std::count(n.begin(), n.end(), "loss_ins_var_one2many"), 1);
  t2.losses.total.backward();
  EXPECT_GT(p2.o2m_instance_maps.grad().abs().sum().item<double>(), 0.0);
}

// Eq. 18 with m = 2 history frames: MCL is the sum of the per-frame
// discrepancies, each frame warped by its own motion; AIFCL searches the
// positive over both frames.
TEST(Criterion, TwoHistoryFramesFeedBothLosses) {
  const auto pred = predictions(1);
  const auto h0 = predictions(2);
  const auto h1 = predictions(5);
  auto b2 = batch();
  b2.history.resize(2);
  b2.history[1].targets = targets();
  auto se2 = at::eye(3).repeat({1, 2, 1, 1});
  se2[0][1][0][2] = 1.5;  // frame 2 back: 1.5 m along x
  b2.history2current_se2 = se2;
  auto only_mcl = small_options();
  only_mcl.loss.aifcl.enabled = false;
  const auto two = Criterion(only_mcl)(pred, {h0, h1}, b2);
  const auto one0 = Criterion(only_mcl)(pred, {h0}, batch());
  auto b1 = batch();
  b1.history[0].targets = targets();
  b1.history2current_se2 = se2.slice(1, 1, 2).contiguous();
  const auto one1 = Criterion(only_mcl)(pred, {h1}, b1);
  EXPECT_NEAR(term(two, "loss_mo"), term(one0, "loss_mo") + term(one1, "loss_mo"), 1e-6);
  EXPECT_GT(term(one1, "loss_mo"), 0.0);
}

// Two GT instances of labels 1 and 2 ((0,0)→(6,12) and (-6,-12)→(0,0), box
// centres 13.4 m apart) and predictions whose queries 1 and 2 sit on them:
// each class has a v, the other class gives its negative.
data::MapTargets two_class_targets() {
  const auto a = at::tensor({0.f, 0.f, 3.f, 6.f, 6.f, 12.f}).reshape({kP, 2});
  const auto b = at::tensor({-6.f, -12.f, -3.f, -6.f, 0.f, 0.f}).reshape({kP, 2});
  data::MapTargets t = targets();
  t.labels = {at::tensor({int64_t{1}, int64_t{2}})};
  t.points = {at::stack({at::stack({a, a.flip(0)}), at::stack({b, b.flip(0)})})};
  return t;
}

models::MapPredictions two_class_predictions(uint64_t seed) {
  auto p = predictions(seed);
  const auto scale = at::tensor({30.f, 60.f}), shift = at::tensor({15.f, 30.f});
  const auto t = two_class_targets();
  at::NoGradGuard ng;
  p.cls_logits[kL - 1][0][2][2] = 3.0;
  p.points[kL - 1][0][1] = (t.points[0][0][0] + shift) / scale + 0.01;
  p.points[kL - 1][0][2] = (t.points[0][1][0] + shift) / scale + 0.01;
  return p;
}

data::Batch two_class_batch(const at::Tensor& se2, size_t frames) {
  data::Batch b;
  b.current.targets = two_class_targets();
  b.history.resize(frames);
  for (auto& h : b.history) h.targets = two_class_targets();
  b.history2current_se2 = se2;
  return b;
}

// AIFCL with m = 2: the positive of each v is the nearest same-class
// history instance over both frames, each frame moved by its own motion.
TEST(Criterion, AifclSearchesPositivesOverEveryHistoryFrame) {
  auto o = small_options();
  o.loss.mcl.enabled = false;
  const auto pred = two_class_predictions(1);
  const auto h0 = two_class_predictions(2);
  const auto h1 = two_class_predictions(5);
  auto se2 = at::eye(3).repeat({1, 2, 1, 1});
  se2[0][1][0][2] = 50.0;  // frame 2 back lies 50 m away: no positive within 2 m
  const auto a2 = Criterion(o)(pred, {h0, h1}, two_class_batch(se2, 2));
  const auto a0 = Criterion(o)(pred, {h0}, two_class_batch(se2.slice(1, 0, 1).contiguous(), 1));
  EXPECT_GT(term(a0, "loss_cst"), 0.0);
  EXPECT_NEAR(term(a2, "loss_cst"), term(a0, "loss_cst"), 1e-6);
  // Frame 1 back moved away instead: the positives come from frame 2 back.
  se2[0][0][0][2] = 50.0;
  se2[0][1][0][2] = 0.0;
  const auto b2 = Criterion(o)(pred, {h0, h1}, two_class_batch(se2, 2));
  const auto b1 = Criterion(o)(pred, {h1}, two_class_batch(se2.slice(1, 1, 2).contiguous(), 1));
  EXPECT_GT(term(b1, "loss_cst"), 0.0);
  EXPECT_NEAR(term(b2, "loss_cst"), term(b1, "loss_cst"), 1e-6);
  EXPECT_GT(std::abs(term(b1, "loss_cst") - term(a0, "loss_cst")), 1e-6)
      << "frames with different embeddings must give different losses";
  // Both frames away: nothing to contrast with.
  se2[0][1][0][2] = 50.0;
  EXPECT_DOUBLE_EQ(term(Criterion(o)(pred, {h0, h1}, two_class_batch(se2, 2)), "loss_cst"), 0.0);
}

}  // namespace
}  // namespace dtcl::losses
