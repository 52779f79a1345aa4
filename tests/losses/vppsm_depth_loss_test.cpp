#include <gtest/gtest.h>

#include <cmath>

#include "losses/depth_loss.h"
#include "losses/vppsm_loss.h"

namespace dtcl::losses {
namespace {

// D = 2 embedding over a 1 × 4 image: pixels (0,0) (2,0) | (10,0) (10,1).
at::Tensor four_pixels() {
  return at::tensor({0.f, 2.f, 10.f, 10.f, 0.f, 0.f, 0.f, 1.f}).reshape({1, 2, 1, 4});
}

at::Tensor two_instances() {  // channel 0 empty, then {p0, p1}, {p2, p3}
  return at::tensor({0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1}, at::kByte).reshape({3, 1, 4});
}

TEST(DiscriminativeLoss, HandComputedPullAndPush) {
  const auto e = four_pixels().requires_grad_();
  const auto d = discriminative_loss(e, {two_instances()}, 0.5, 10.0);
  // μ1 = (1, 0): both pixels at distance 1 → (1 − 0.5)² = 0.25; μ2 = (10, 0.5):
  // distances 0.5 → 0. L_var = (0.25 + 0) / 2.
  EXPECT_NEAR(d.var.item<double>(), 0.125, 1e-6);
  // ‖μ1 − μ2‖ = √81.25; (10 − √81.25)² over 2 ordered pairs / (2·1).
  const double h = 10.0 - std::sqrt(81.25);
  EXPECT_NEAR(d.dist.item<double>(), h * h, 1e-5);
  (d.var + d.dist).backward();
  EXPECT_GT(e.grad().abs().sum().item<double>(), 0.0);
  // With the release's δ_d = 3 the centres are already far enough apart.
  EXPECT_NEAR(discriminative_loss(four_pixels(), {two_instances()}, 0.5, 3.0).dist.item<double>(),
              0.0, 1e-9);
}

TEST(DiscriminativeLoss, SingleInstanceAndEmptyGt) {
  auto one = two_instances();
  one[2].zero_();
  const auto d1 = discriminative_loss(four_pixels(), {one}, 0.5, 10.0);
  EXPECT_NEAR(d1.var.item<double>(), 0.25, 1e-6);  // K = 1
  EXPECT_DOUBLE_EQ(d1.dist.item<double>(), 0.0);
  const auto e = four_pixels().requires_grad_();
  const auto d0 = discriminative_loss(e, {at::zeros({1, 1, 4}, at::kByte)}, 0.5, 3.0);
  EXPECT_DOUBLE_EQ(d0.var.item<double>(), 0.0);
  EXPECT_DOUBLE_EQ(d0.dist.item<double>(), 0.0);
  (d0.var + d0.dist).backward();  // attached, finite, zero gradient
  EXPECT_DOUBLE_EQ(e.grad().abs().sum().item<double>(), 0.0);
}

TEST(DiscriminativeLoss, OnePixelInstanceHasFiniteGradient) {
  const auto e = four_pixels().requires_grad_();
  const auto m = at::tensor({0, 0, 0, 0, 1, 0, 0, 0}, at::kByte).reshape({2, 1, 4});
  const auto d = discriminative_loss(e, {m}, 0.5, 3.0);
  (d.var + d.dist).backward();
  EXPECT_TRUE(at::isfinite(e.grad()).all().item<bool>());
}

TEST(SemanticCe, PlainMeanOverKeptPixels) {
  const auto logits = at::zeros({1, 2, 1, 2});
  const auto lab = at::tensor({int64_t{0}, int64_t{1}}).reshape({1, 1, 2});
  // CE at uniform logits is ln 2, weighted 1 and 3, plain mean over 2 pixels.
  EXPECT_NEAR(semantic_ce_loss(logits, lab, {1.0, 3.0}).item<double>(), 2 * std::log(2.0), 1e-6);
  const auto ign = at::tensor({int64_t{0}, int64_t{255}}).reshape({1, 1, 2});
  EXPECT_NEAR(semantic_ce_loss(logits, ign, {1.0, 3.0}).item<double>(), std::log(2.0), 1e-6);
}

TEST(DepthLoss, TargetsTakeTheNearestReturnPerPatch) {
  // 2 × 4 image → 1 × 2 grid; left patch has returns 3.2 and 2.1 m, right
  // patch only an out-of-range 40 m return (background).
  auto d = at::zeros({1, 1, 2, 4});
  d[0][0][0][1] = 3.2;
  d[0][0][1][0] = 2.1;
  d[0][0][1][3] = 40.0;
  const auto t = depth_targets(d, 1, 2, 1.0, 0.5, 4);  // bins [1, 1.5) .. [2.5, 3)
  ASSERT_EQ(t.sizes(), (at::IntArrayRef{1, 1, 4, 1, 2}));
  EXPECT_EQ(t.select(4, 0).flatten().argmax().item<int64_t>(), 2);  // floor((2.1 − 1) / 0.5)
  EXPECT_DOUBLE_EQ(t.select(4, 0).sum().item<double>(), 1.0);
  EXPECT_DOUBLE_EQ(t.select(4, 1).sum().item<double>(), 0.0);
  // Uniform probabilities: −ln 0.25 − 3 ln 0.75 on the one foreground cell.
  const auto p = at::full({1, 1, 4, 1, 2}, 0.25).requires_grad_();
  const auto l = depth_loss(p, t, DepthLossForm::kAllBins).normalized();
  EXPECT_NEAR(l.item<double>(), -std::log(0.25) - 3 * std::log(0.75), 1e-5);
  l.backward();
  EXPECT_DOUBLE_EQ(p.grad().select(4, 1).abs().sum().item<double>(), 0.0);  // background ignored
}

TEST(DepthLoss, AllBackgroundIsZero) {
  const auto t = depth_targets(at::zeros({1, 2, 4, 4}), 2, 2, 1.0, 0.5, 68);
  for (auto form : {DepthLossForm::kAllBins, DepthLossForm::kTrueBin}) {
    EXPECT_DOUBLE_EQ(
        depth_loss(at::full({1, 2, 68, 2, 2}, 1.0 / 68), t, form).normalized().item<double>(), 0.0);
  }
}

}  // namespace
}  // namespace dtcl::losses
