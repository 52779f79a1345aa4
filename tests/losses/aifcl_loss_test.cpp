#include <gtest/gtest.h>

#include <cmath>

#include "losses/aifcl_loss.h"

namespace dtcl::losses {
namespace {

AifclInstances make(std::vector<int64_t> labels, std::vector<float> cost, const at::Tensor& emb,
                    std::vector<float> centres) {
  AifclInstances s;
  const auto n = static_cast<int64_t>(labels.size());
  s.labels = at::tensor(labels, at::kLong);
  s.cost = at::tensor(cost);
  s.embeddings = emb;
  s.centres = at::tensor(centres).reshape({n, 2});
  return s;
}

at::Tensor identity_se2() { return at::eye(3).unsqueeze(0); }

at::Tensor translation_se2(float tx, float ty) {
  auto m = at::eye(3);
  m[0][2] = tx;
  m[1][2] = ty;
  return m.unsqueeze(0);
}

// Current: v (class 0) and one class-1 negative; history: the class-0
// positive at the same place and a class-1 instance far away.
struct Scene {
  at::Tensor v = at::tensor({1.0f, 0.0f}).reshape({1, 2}).requires_grad_();
  at::Tensor neg = at::tensor({0.0f, 1.0f}).reshape({1, 2});
  AifclInputs cur() const { return {make({0, 1}, {0.1f, 0.2f}, at::cat({v, neg}), {0, 0, 8, 8})}; }
  AifclInputs hist(float x0 = 0) const {
    return {make({0, 1}, {0.f, 0.f}, at::tensor({2.f, 0.f, 0.f, 3.f}).reshape({2, 2}),
                 {x0, 0, -20, -20})};
  }
};

TEST(Aifcl, HandComputedSingleTerm) {
  Scene s;
  AifclOptions opt;
  const auto l = aifcl_loss(s.cur(), s.hist(), identity_se2(), 2, opt, nullptr);
  // Only class 0 has a positive: z = v·k⁻ − v·k⁺ = 0 − 2; log(1 + e^z).
  EXPECT_NEAR(l.item<double>(), std::log1p(std::exp(-2.0)), 1e-6);
}

TEST(Aifcl, PositiveNeedsEgoMotionCompensation) {
  Scene s;
  AifclOptions opt;  // radius 2 m
  // The history positive sits at x = −5 m in its own frame; the ego moved so
  // that history → current adds +5 m: it lands on v.
  EXPECT_NEAR(
      aifcl_loss(s.cur(), s.hist(-5), translation_se2(5, 0), 2, opt, nullptr).item<double>(),
      std::log1p(std::exp(-2.0)), 1e-6);
  // Without the compensation it is 5 m away: no history match, no loss.
  const auto none = aifcl_loss(s.cur(), s.hist(-5), identity_se2(), 2, opt, nullptr);
  EXPECT_DOUBLE_EQ(none.item<double>(), 0.0);
  none.backward();  // attached and finite
  EXPECT_DOUBLE_EQ(s.v.grad().abs().sum().item<double>(), 0.0);
}

TEST(Aifcl, EmptySetsGiveZeroNotNan) {
  Scene s;
  AifclOptions opt;
  AifclInputs empty_hist = {make({}, {}, at::zeros({0, 2}), {})};
  EXPECT_DOUBLE_EQ(aifcl_loss(s.cur(), empty_hist, identity_se2(), 2, opt, nullptr).item<double>(),
                   0.0);
  // No other label in the current frame → no negatives → nothing.
  AifclInputs only_v = {make({0}, {0.1f}, s.v, {0, 0})};
  EXPECT_DOUBLE_EQ(aifcl_loss(only_v, s.hist(), identity_se2(), 2, opt, nullptr).item<double>(),
                   0.0);
  AifclInputs no_cur = {make({}, {}, at::zeros({0, 2}), {})};
  EXPECT_DOUBLE_EQ(aifcl_loss(no_cur, s.hist(), identity_se2(), 2, opt, nullptr).item<double>(),
                   0.0);
}

TEST(Aifcl, StableForHugeLogits) {
  Scene s;
  AifclOptions opt;
  // v·k⁻ − v·k⁺ = 1e4: log(1 + e^1e4) = 1e4 exactly in float, no overflow.
  AifclInputs cur = {make({0, 1}, {0.1f, 0.2f},
                          at::tensor({100.f, 0.f, 100.f, 0.f}).reshape({2, 2}), {0, 0, 8, 8})};
  AifclInputs hist = {make({0}, {0.f}, at::tensor({0.f, 0.f}).reshape({1, 2}), {0, 0})};
  EXPECT_NEAR(aifcl_loss(cur, hist, identity_se2(), 2, opt, nullptr).item<double>(), 1e4, 1e-2);
}

TEST(Aifcl, MaxVAndBestScoreFirst) {
  // Two class-0 candidates; max_v = 1 keeps the lower-cost one (the second).
  const auto emb = at::tensor({5.f, 0.f, 1.f, 0.f, 0.f, 1.f}).reshape({3, 2});
  AifclInputs cur = {make({0, 0, 1}, {0.9f, 0.1f, 0.2f}, emb, {0, 0, 0, 0, 8, 8})};
  Scene s;
  AifclOptions opt;
  opt.max_v = 1;
  EXPECT_NEAR(aifcl_loss(cur, s.hist(), identity_se2(), 2, opt, nullptr).item<double>(),
              std::log1p(std::exp(-2.0)), 1e-6);
  opt.max_v = 2;  // both: log(1 + e^-2 + e^-10)
  EXPECT_NEAR(aifcl_loss(cur, s.hist(), identity_se2(), 2, opt, nullptr).item<double>(),
              std::log1p(std::exp(-2.0) + std::exp(-10.0)), 1e-6);
}

TEST(Aifcl, GradientPullsVTowardItsPositive) {
  Scene s;
  AifclOptions opt;
  const auto k_pos = at::tensor({2.f, 0.f});
  const auto k_neg = at::tensor({0.f, 1.f});
  auto v = at::tensor({0.2f, 0.9f}).reshape({1, 2}).requires_grad_();
  double first = 0, last = 0;
  for (int step = 0; step < 20; ++step) {
    AifclInputs cur = {make({0, 1}, {0.1f, 0.2f}, at::cat({v, s.neg}), {0, 0, 8, 8})};
    const auto l = aifcl_loss(cur, s.hist(), identity_se2(), 2, opt, nullptr);
    if (step == 0) first = l.item<double>();
    last = l.item<double>();
    l.backward();
    {
      const at::NoGradGuard g;
      if (step == 0) {
        // The descent direction is σ(z)·(k⁺ − k⁻).
        const auto dir = -v.grad()[0];
        EXPECT_GT(at::dot(dir, k_pos - k_neg).item<double>(), 0.0);
      }
      v.sub_(v.grad() * 0.5);
      v.grad().zero_();
    }
  }
  EXPECT_LT(last, first);
  const auto vf = v.detach()[0];
  EXPECT_GT(at::dot(vf, k_pos).item<double>() - at::dot(vf, k_neg).item<double>(), 0.5);
}

TEST(Aifcl, MemoryBankAddsLastStepNegatives) {
  Scene s;
  AifclOptions opt;
  opt.memory_bank = true;
  AifclMemory mem;
  mem.bank = {at::Tensor(), at::tensor({0.f, 0.f, -1.f, 0.f}).reshape({2, 2})};
  // Class-1 negatives now: current (0, 1) plus the bank's (0, 0) and (−1, 0).
  const auto l = aifcl_loss(s.cur(), s.hist(), identity_se2(), 2, opt, &mem);
  EXPECT_NEAR(l.item<double>(), std::log1p(std::exp(-2.0) + std::exp(-2.0) + std::exp(-3.0)), 1e-6);
  // The bank now holds this step's v of each class.
  ASSERT_EQ(mem.bank.size(), 2u);
  EXPECT_TRUE(mem.bank[0].equal(s.v.detach()));
  EXPECT_TRUE(mem.bank[1].equal(s.neg));
}

}  // namespace
}  // namespace dtcl::losses
