// MapTRv2's auxiliary losses with values derived by hand: the BCE-with-logits
// segmentation term on a 2 × 3 mask (sum, count, gradient), the union of
// per-class masks, the depth loss's two reductions on a 3-bin case, and the
// criterion's loss_seg / loss_pv_seg terms (weights, names, missing input).
#include <gtest/gtest.h>

#include <cmath>

#include "losses/criterion.h"
#include "losses/depth_loss.h"
#include "losses/seg_loss.h"
#include "test_paths.h"

namespace dtcl::losses {
namespace {

const double kLn2 = std::log(2.0), kLn3 = std::log(3.0);

// logits [[0, ln3, −ln3], [ln3, 0, 0]], targets [[1, 1, 0], [0, 0, 1]], w = 4:
//   (0,0) pos σ=.5: 4 ln2      (0,1) pos σ=.75: −4 ln .75   (0,2) neg σ=.25: −ln .75
//   (1,0) neg σ=.75: −ln .25    (1,1) neg σ=.5: ln2          (1,2) pos σ=.5: 4 ln2
// Σ = 9 ln2 + 2 ln2 − 5 ln .75 = 11 ln2 − 5 ln .75, over 6 elements.
at::Tensor logits_2x3() {
  return at::tensor({0.0, kLn3, -kLn3, kLn3, 0.0, 0.0}, at::kDouble).reshape({1, 1, 2, 3});
}
at::Tensor mask_2x3() {
  return at::tensor({1.0, 1.0, 0.0, 0.0, 0.0, 1.0}, at::kDouble).reshape({1, 1, 2, 3});
}

TEST(SegBceLoss, SumAndCountOnATwoByThreeMask) {
  const auto s = seg_bce_loss(logits_2x3(), mask_2x3(), 4.0);
  EXPECT_NEAR(s.sum.item<double>(), 11 * kLn2 - 5 * std::log(0.75), 1e-12);
  EXPECT_DOUBLE_EQ(s.count, 6.0);
  EXPECT_NEAR(s.normalized().item<double>(), (11 * kLn2 - 5 * std::log(0.75)) / 6, 1e-12);
  // pos_weight 1 is the plain BCE: every σ=.5 element costs ln2.
  const auto plain = seg_bce_loss(at::zeros({1, 1, 2, 3}, at::kDouble), mask_2x3(), 1.0);
  EXPECT_NEAR(plain.sum.item<double>(), 6 * kLn2, 1e-12);
}

TEST(SegBceLoss, GradientIsMinusWTimesOneMinusSigmaOnPositivesAndSigmaOnNegatives) {
  auto x = logits_2x3().requires_grad_();
  seg_bce_loss(x, mask_2x3(), 4.0).sum.backward();
  const auto g = x.grad().flatten();
  const double expect[6] = {-4 * 0.5, -4 * 0.25, 0.25, 0.75, 0.5, -4 * 0.5};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(g[i].item<double>(), expect[i], 1e-12) << i;
}

TEST(SegBceLoss, RefusesMismatchedShapes) {
  EXPECT_THROW(seg_bce_loss(at::zeros({1, 1, 2, 3}), at::zeros({1, 1, 3, 2}), 1.0), c10::Error);
}

TEST(SegTargets, OneLogitTakesTheUnionOfTheClassMasks) {
  auto m = at::zeros({1, 3, 1, 3}, at::kByte);
  m[0][0][0][0] = 1;
  m[0][2][0][0] = 1;
  m[0][1][0][2] = 1;
  const auto u = seg_targets(m, 1, 1);
  ASSERT_EQ(u.sizes(), (at::IntArrayRef{1, 1, 1, 3}));
  EXPECT_TRUE(at::equal(u.flatten(), at::tensor({1.f, 0.f, 1.f})));
  EXPECT_TRUE(at::equal(seg_targets(m, 3, 1), m.to(at::kFloat)));
  EXPECT_THROW(seg_targets(m, 2, 1), c10::Error);
}

// Three bins, two cells: cell 0's depth falls in bin 1, cell 1 is background.
// probs (0.2, 0.5, 0.3) in cell 0, uniform in cell 1.
struct ThreeBins {
  at::Tensor probs, targets;
  ThreeBins() {
    probs = at::tensor({0.2, 1 / 3.0, 0.5, 1 / 3.0, 0.3, 1 / 3.0}, at::kDouble)
                .reshape({1, 1, 3, 1, 2});
    targets = at::zeros({1, 1, 3, 1, 2}, at::kDouble);
    targets[0][0][1][0][0] = 1.0;
  }
};

TEST(DepthLoss, TrueBinFormCountsOnlyTheTrueBin) {
  ThreeBins c;
  auto p = c.probs.clone().requires_grad_();
  const auto s = depth_loss(p, c.targets, DepthLossForm::kTrueBin);
  EXPECT_NEAR(s.sum.item<double>(), -std::log(0.5), 1e-12);
  EXPECT_DOUBLE_EQ(s.count, 1.0);
  s.sum.backward();
  // d(−ln p)/dp = −1/p at the true bin, nothing elsewhere.
  EXPECT_NEAR(p.grad()[0][0][1][0][0].item<double>(), -2.0, 1e-9);
  EXPECT_DOUBLE_EQ(p.grad().abs().sum().item<double>() - 2.0, 0.0);
}

TEST(DepthLoss, AllBinsFormSumsEveryBinOfAForegroundCell) {
  ThreeBins c;
  auto p = c.probs.clone().requires_grad_();
  const auto s = depth_loss(p, c.targets, DepthLossForm::kAllBins);
  EXPECT_NEAR(s.sum.item<double>(), -std::log(0.8) - std::log(0.5) - std::log(0.7), 1e-12);
  EXPECT_DOUBLE_EQ(s.count, 1.0);
  s.sum.backward();
  // Negative bins: d(−ln(1 − p))/dp = 1/(1 − p); the background cell none.
  EXPECT_NEAR(p.grad()[0][0][0][0][0].item<double>(), 1 / 0.8, 1e-9);
  EXPECT_NEAR(p.grad()[0][0][2][0][0].item<double>(), 1 / 0.7, 1e-9);
  EXPECT_DOUBLE_EQ(p.grad().select(4, 1).abs().sum().item<double>(), 0.0);
}

TEST(DepthLoss, NoForegroundIsAZeroSumOverAZeroCount) {
  ThreeBins c;
  const auto s = depth_loss(c.probs, at::zeros_like(c.targets), DepthLossForm::kTrueBin);
  EXPECT_DOUBLE_EQ(s.sum.item<double>(), 0.0);
  EXPECT_DOUBLE_EQ(s.count, 0.0);
  EXPECT_DOUBLE_EQ(s.normalized().item<double>(), 0.0);  // / max(1, 0)
}

// The criterion's terms: weight × sum / count, named as MapTRv2 logs them.
TEST(Criterion, AuxSegTermsAreWeightedMeansNamedAsMapTRv2) {
  CriterionOptions o;
  o.range = Range2d{-15, -30, 15, 30};
  o.num_classes = 3;
  o.loss.vppsm.enabled = o.loss.aifcl.enabled = o.loss.mcl.enabled = false;
  o.loss.seg.enabled = o.loss.pv_seg.enabled = true;  // defaults: (w 1, pw 4), (w 2, pw 1)
  Criterion crit(o);
  models::MapPredictions p;
  p.cls_logits = at::zeros({1, 1, 2, 3}).requires_grad_();
  p.points = at::full({1, 1, 2, 2, 2}, 0.5).requires_grad_();
  p.seg = logits_2x3().to(at::kFloat).requires_grad_();    // [1, 1, 2, 3]
  p.pv_seg = at::zeros({1, 2, 1, 1, 2}).requires_grad_();  // 2 cameras, 1 × 2 grid
  data::Batch b;
  b.current.targets.labels = {at::zeros({0}, at::kLong)};
  b.current.targets.points = {at::zeros({0, 2, 2, 2})};
  auto bev = at::zeros({1, 3, 2, 3}, at::kByte);  // classes 0 and 2 carry the 2 × 3 mask
  bev[0][0][0][0] = bev[0][0][0][1] = 1;
  bev[0][2][1][2] = 1;
  b.current.targets.bev_seg_mask = bev;
  auto pv = at::zeros({1, 2, 3, 1, 2}, at::kByte);
  pv[0][1][1][0][1] = 1;  // camera 1, class 1, cell 1
  b.current.targets.pv_seg_mask = pv;
  const auto t = crit(p, {}, b);
  EXPECT_NEAR(t.losses.at("loss_seg").item<double>(), (11 * kLn2 - 5 * std::log(0.75)) / 6, 1e-6);
  // every element ln2, mean ln2, × 2
  EXPECT_NEAR(t.losses.at("loss_pv_seg").item<double>(), 2.0 * kLn2, 1e-6);
  const std::vector<std::string> names = t.losses.names();
  EXPECT_EQ(names.end()[-2], "loss_seg");
  EXPECT_EQ(names.back(), "loss_pv_seg");
  t.losses.total.backward();
  EXPECT_NEAR(p.pv_seg.grad()[0][1][0][0][1].item<double>(), 2.0 * -0.5 / 4, 1e-6);
  EXPECT_NEAR(p.pv_seg.grad()[0][0][0][0][1].item<double>(), 2.0 * 0.5 / 4, 1e-6);

  data::Batch missing = b;
  missing.current.targets.pv_seg_mask = at::Tensor();
  DTCL_EXPECT_THROW_CONTAINS(crit(p, {}, missing),
                             "the batch has no perspective segmentation masks (data.aux_seg.pv)");
}

}  // namespace
}  // namespace dtcl::losses
