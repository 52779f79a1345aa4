#include <gtest/gtest.h>

#include <cmath>

#include "losses/detection_loss.h"
#include "losses/map_matcher.h"

namespace dtcl::losses {
namespace {

const Range2d kRange{-15, -30, 15, 30};

// An open 3-point GT polyline (metres) with its two orderings, S = 2.
at::Tensor open_gt(const at::Tensor& pts_m) {
  return at::stack({pts_m, pts_m.flip(0)}).unsqueeze(0);  // [1, 2, P, 2]
}

TEST(FocalLoss, HandComputedValues) {
  // logit 0 → p = 0.5; target 1: α·(1−p)^γ·ln 2; target 0: (1−α)·p^γ·ln 2.
  const auto l = at::zeros({2});
  const auto t = at::tensor({1.0f, 0.0f});
  const double expect = 0.25 * 0.25 * std::log(2.0) + 0.75 * 0.25 * std::log(2.0);
  EXPECT_NEAR(sigmoid_focal_sum(l, t, 0.25, 2.0).item<double>(), expect, 1e-6);
  // γ = 0, α = 0.5 is half the BCE: logit 2, target 1 → 0.5·log(1 + e^-2).
  EXPECT_NEAR(sigmoid_focal_sum(at::tensor({2.0f}), at::tensor({1.0f}), 0.5, 0.0).item<double>(),
              0.5 * std::log1p(std::exp(-2.0)), 1e-6);
}

TEST(Matcher, PicksTheOrderingAndTheCheapestQuery) {
  const auto gt_m = at::tensor({0.0f, 0.0f, 3.0f, 6.0f, 6.0f, 12.0f}).reshape({3, 2});
  const auto gt = normalize_targets(at::tensor({int64_t{1}}), open_gt(gt_m), kRange);
  // Query 1 is the GT drawn backwards; query 0 is far away.
  const auto far = normalize_points(gt_m + 10, kRange);
  const auto rev = normalize_points(gt_m.flip(0), kRange);
  const auto pts = at::stack({far, rev});
  const auto logits = at::zeros({2, 3});
  const auto m = match_instances(logits, pts, gt, MatcherOptions{});
  ASSERT_EQ(m.size(), 1);
  EXPECT_EQ(m.pred_idx.item<int64_t>(), 1);
  EXPECT_EQ(m.ordering.item<int64_t>(), 1);
  // Cost = focal cost at p = 0.5 (weight 2) + 0 point cost.
  const double focal = 0.25 * 0.25 * std::log(2.0) - 0.75 * 0.25 * std::log(2.0);
  EXPECT_NEAR(m.cost.item<double>(), 2 * focal, 1e-5);
}

TEST(Matcher, PaddedOrderingsNeverWinAndMoreGtThanQueries) {
  auto pts_m = at::full({3, 2, 2, 2}, -10000.0f);
  for (int g = 0; g < 3; ++g) {
    pts_m[g][0] = at::tensor({0.0f, float(g), 1.0f, float(g)}).reshape({2, 2});
  }
  const auto gt =
      normalize_targets(at::tensor({int64_t{0}, int64_t{1}, int64_t{2}}), pts_m, kRange);
  EXPECT_EQ(gt.valid.sum().item<int64_t>(), 3);
  const auto q = normalize_points(at::tensor({0.0f, 2.0f, 1.0f, 2.0f}).reshape({1, 2, 2}), kRange);
  const auto m = match_instances(at::zeros({1, 3}), q, gt, MatcherOptions{});
  ASSERT_EQ(m.size(), 1);  // min(Q = 1, G = 3)
  EXPECT_EQ(m.gt_idx.item<int64_t>(), 2);
  EXPECT_EQ(m.ordering.item<int64_t>(), 0);
}

TEST(DetectionLoss, OrderingInvarianceOfThePointLoss) {
  // Reversing an open GT polyline or rolling a closed one leaves the loss unchanged.
  const auto a = at::tensor({0.0f, 0.0f, 3.0f, 1.0f, 6.0f, 3.0f}).reshape({3, 2});
  const auto sq = at::tensor({0.f, 0.f, 2.f, 0.f, 2.f, 2.f, 0.f, 2.f, 0.f, 0.f}).reshape({5, 2});
  auto closed_orderings = [](const at::Tensor& ring) {  // roll the open ring, close it
    std::vector<at::Tensor> v;
    const auto open = ring.slice(0, 0, 4);
    for (int s = 0; s < 4; ++s) {
      const auto r = open.roll(-s, 0);
      v.push_back(at::cat({r, r.slice(0, 0, 1)}));
    }
    return at::stack(v);
  };
  const auto pred_open = normalize_points(a + 0.3, kRange).unsqueeze(0).unsqueeze(0);
  const auto logits = at::zeros({1, 1, 3});
  DetectionLossOptions opt;
  auto loss_for = [&](const at::Tensor& gt_pts, const at::Tensor& p) {
    std::vector<NormalizedTargets> gts = {
        normalize_targets(at::tensor({int64_t{0}}), gt_pts, kRange)};
    std::vector<Match> m = {match_instances(logits[0], p[0], gts[0], MatcherOptions{})};
    return detection_loss(logits, p, m, gts, 1.0, opt);
  };
  const auto fwd = loss_for(open_gt(a), pred_open);
  const auto bwd = loss_for(open_gt(a.flip(0)), pred_open);
  EXPECT_NEAR(fwd.pts.item<double>(), bwd.pts.item<double>(), 1e-6);
  EXPECT_NEAR(fwd.dir.item<double>(), bwd.dir.item<double>(), 1e-6);
  // 6 coordinates each off by 0.3 m: 3·(0.3/30 + 0.3/60) normalised, × 5.
  EXPECT_NEAR(fwd.pts.item<double>(), 5 * 3 * (0.3 / 30 + 0.3 / 60), 1e-5);
  EXPECT_NEAR(fwd.dir.item<double>(), 0.0, 1e-6);  // translated: same directions

  const auto pred_sq =
      normalize_points(closed_orderings(sq)[1] + 0.1, kRange).unsqueeze(0).unsqueeze(0);
  const auto c0 = loss_for(closed_orderings(sq).unsqueeze(0), pred_sq);
  const auto c1 = loss_for(
      closed_orderings(sq.slice(0, 0, 4).roll(-3, 0).repeat({2, 1}).slice(0, 0, 5)).unsqueeze(0),
      pred_sq);
  EXPECT_NEAR(c0.pts.item<double>(), c1.pts.item<double>(), 1e-6);
  EXPECT_NEAR(c0.pts.item<double>(), 5 * 5 * (0.1 / 30 + 0.1 / 60), 1e-5);
}

TEST(DetectionLoss, DirectionOfAReversedPrediction) {
  // GT ordering set holds only the forward ordering (S = 1), so a reversed
  // prediction pays 1 − cos = 2 on each of its 2 segments.
  const auto a = at::tensor({0.0f, 0.0f, 3.0f, 0.0f, 6.0f, 0.0f}).reshape({3, 2});
  std::vector<NormalizedTargets> gts = {
      normalize_targets(at::tensor({int64_t{0}}), a.unsqueeze(0).unsqueeze(0), kRange)};
  const auto p = normalize_points(a.flip(0), kRange).unsqueeze(0).unsqueeze(0);
  const auto logits = at::zeros({1, 1, 2});
  std::vector<Match> m = {match_instances(logits[0], p[0], gts[0], MatcherOptions{})};
  DetectionLossOptions opt;
  const auto t = detection_loss(logits, p, m, gts, 1.0, opt);
  EXPECT_NEAR(t.dir.item<double>(), 0.005 * 4.0, 1e-7);
  opt.with_dir = false;
  EXPECT_DOUBLE_EQ(detection_loss(logits, p, m, gts, 1.0, opt).dir.item<double>(), 0.0);
}

TEST(DetectionLoss, EmptyGtIsAllBackground) {
  std::vector<NormalizedTargets> gts = {normalize_targets(at::Tensor(), at::Tensor(), kRange)};
  const auto logits = at::zeros({1, 4, 3}).requires_grad_();
  const auto p = at::rand({1, 4, 5, 2}).requires_grad_();
  std::vector<Match> m = {match_instances(logits[0], p[0], gts[0], MatcherOptions{})};
  EXPECT_EQ(m[0].size(), 0);
  const auto t = detection_loss(logits, p, m, gts, 0.0, DetectionLossOptions{});
  // 12 negatives at p = 0.5: (1−α)·p^γ·ln 2 each, × 2, normaliser clamped to 1.
  EXPECT_NEAR(t.cls.item<double>(), 2 * 12 * 0.75 * 0.25 * std::log(2.0), 1e-5);
  EXPECT_DOUBLE_EQ(t.pts.item<double>(), 0.0);
  (t.cls + t.pts + t.dir).backward();
  EXPECT_TRUE(p.grad().defined());
  EXPECT_GT(logits.grad().abs().sum().item<double>(), 0.0);
}

TEST(DetectionLoss, NormalisedByNumPos) {
  const auto a = at::tensor({0.0f, 0.0f, 3.0f, 1.0f}).reshape({2, 2});
  std::vector<NormalizedTargets> gts = {
      normalize_targets(at::tensor({int64_t{2}}), open_gt(a), kRange)};
  const auto p = normalize_points(a + 0.6, kRange).unsqueeze(0).unsqueeze(0);
  const auto logits = at::zeros({1, 1, 3});
  std::vector<Match> m = {match_instances(logits[0], p[0], gts[0], MatcherOptions{})};
  const auto one = detection_loss(logits, p, m, gts, 1.0, DetectionLossOptions{});
  const auto four = detection_loss(logits, p, m, gts, 4.0, DetectionLossOptions{});
  EXPECT_NEAR(four.pts.item<double>() * 4, one.pts.item<double>(), 1e-6);
  EXPECT_NEAR(four.cls.item<double>() * 4, one.cls.item<double>(), 1e-6);
}

}  // namespace
}  // namespace dtcl::losses
