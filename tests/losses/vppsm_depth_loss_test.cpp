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

// The loss written instance by instance, as the formula in vppsm_loss.h
// reads: the reference the batched implementation is compared with.
DiscriminativeTerms per_instance_reference(const at::Tensor& emb,
                                           const std::vector<at::Tensor>& masks, double dv,
                                           double dd) {
  auto var = emb.sum() * 0.0, dist = emb.sum() * 0.0;
  for (int64_t b = 0; b < emb.size(0); ++b) {
    const auto e = emb[b].flatten(1);
    const auto m = masks[static_cast<size_t>(b)].to(at::kBool).flatten(1);
    std::vector<at::Tensor> centres;
    auto var_b = emb.sum() * 0.0;
    for (int64_t k = 0; k < m.size(0); ++k) {
      if (m[k].sum().item<int64_t>() == 0) continue;
      const auto pix = e.index({at::indexing::Slice(), m[k]});
      const auto mu = pix.mean(1, true);
      const auto d = ((pix - mu).pow(2).sum(0) + 1e-12).sqrt();
      var_b = var_b + (d - dv).clamp_min(0).pow(2).mean();
      centres.push_back(mu.squeeze(1));
    }
    const auto kk = static_cast<int64_t>(centres.size());
    if (kk == 0) continue;
    var = var + var_b / static_cast<double>(kk);
    if (kk < 2) continue;
    const auto mu = at::stack(centres);
    for (int64_t i = 0; i < kk; ++i) {
      for (int64_t j = 0; j < kk; ++j) {
        if (i == j) continue;
        const auto pd = ((mu[i] - mu[j]).pow(2).sum() + 1e-12).sqrt();
        dist = dist + (dd - pd).clamp_min(0).pow(2) / static_cast<double>(kk * (kk - 1));
      }
    }
  }
  return {var / static_cast<double>(emb.size(0)), dist / static_cast<double>(emb.size(0))};
}

TEST(DiscriminativeLoss, BatchedEqualsThePerInstanceFormula) {
  // Two samples of 16-channel maps over 9 x 7 pixels; sample 0 has
  // overlapping masks, an empty channel and a one-pixel instance, sample 1
  // a single instance (no push term). Values and gradients must agree.
  at::manual_seed(3);
  const auto base = at::randn({2, 16, 9, 7});
  auto m0 = at::rand({6, 9, 7}).lt(0.3).to(at::kByte);
  m0[0].zero_();
  m0[3].zero_();
  m0[4].zero_();
  m0[4][2][5] = 1;
  auto m1 = at::zeros({3, 9, 7}, at::kByte);
  m1[1].slice(0, 2, 5).fill_(1);
  const std::vector<at::Tensor> masks{m0, m1};
  for (const double dd : {3.0, 30.0}) {  // centres apart / all pairs pushed
    const auto e1 = base.clone().requires_grad_();
    const auto e2 = base.clone().requires_grad_();
    const auto got = discriminative_loss(e1, masks, 0.5, dd);
    const auto want = per_instance_reference(e2, masks, 0.5, dd);
    EXPECT_NEAR(got.var.item<double>(), want.var.item<double>(), 1e-5) << dd;
    EXPECT_NEAR(got.dist.item<double>(), want.dist.item<double>(), 1e-4) << dd;
    EXPECT_GT(got.var.item<double>(), 0.0);
    (got.var + 0.1 * got.dist).backward();
    (want.var + 0.1 * want.dist).backward();
    EXPECT_TRUE(at::allclose(e1.grad(), e2.grad(), 1e-4, 1e-6)) << dd;
    EXPECT_GT(e1.grad().abs().sum().item<double>(), 0.0);
  }
  const auto d30 = discriminative_loss(base, masks, 0.5, 30.0);
  EXPECT_GT(d30.dist.item<double>(), 0.0);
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
  const auto l = depth_loss(p, t);
  EXPECT_NEAR(l.item<double>(), -std::log(0.25) - 3 * std::log(0.75), 1e-5);
  l.backward();
  EXPECT_DOUBLE_EQ(p.grad().select(4, 1).abs().sum().item<double>(), 0.0);  // background ignored
}

TEST(DepthLoss, AllBackgroundIsZero) {
  const auto t = depth_targets(at::zeros({1, 2, 4, 4}), 2, 2, 1.0, 0.5, 68);
  EXPECT_DOUBLE_EQ(depth_loss(at::full({1, 2, 68, 2, 2}, 1.0 / 68), t).item<double>(), 0.0);
}

}  // namespace
}  // namespace dtcl::losses
