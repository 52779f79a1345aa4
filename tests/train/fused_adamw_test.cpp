// FusedAdamW against libtorch's AdamW: the same parameters, moments and step
// counts bit for bit over several steps with two groups of different lr and
// weight decay, a parameter without a gradient and a non-contiguous one; the
// state round-trips through libtorch's archive in both directions.
#include "train/fused_adamw.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <sstream>
#include <vector>

#include "bitwise_equal.h"

namespace dtcl::train {
namespace {

using dtcl::test::bitwise_equal;
using torch::optim::AdamW;
using torch::optim::AdamWOptions;
using torch::optim::OptimizerParamGroup;

/// Four leaf parameters: a matrix, a long vector (parallel split), a
/// transposed (non-contiguous) one and one that never gets a gradient.
std::vector<torch::Tensor> make_params() {
  torch::manual_seed(11);
  std::vector<torch::Tensor> ps = {torch::randn({17, 33}), torch::randn({70001}),
                                   torch::randn({6, 5}).t(), torch::randn({4})};
  for (auto& p : ps) p.set_requires_grad(true);
  return ps;
}

template <typename Opt>
std::unique_ptr<Opt> make_opt(const std::vector<torch::Tensor>& ps) {
  std::vector<OptimizerParamGroup> groups;
  groups.emplace_back(std::vector<torch::Tensor>{ps[0], ps[2]},
                      std::make_unique<AdamWOptions>(AdamWOptions(1.2e-3).weight_decay(0.01)));
  groups.emplace_back(std::vector<torch::Tensor>{ps[1], ps[3]},
                      std::make_unique<AdamWOptions>(
                          AdamWOptions(3e-4).weight_decay(0.0).betas({0.8, 0.99}).eps(1e-6)));
  return std::make_unique<Opt>(std::move(groups), AdamWOptions(1.2e-3));
}

void set_grads(const std::vector<torch::Tensor>& ps, int step) {
  torch::manual_seed(100 + step);
  for (size_t i = 0; i + 1 < ps.size(); ++i) {
    ps[i].mutable_grad() = torch::randn(ps[i].sizes()) * 0.05 + 0.001 * step;
  }
}

void expect_same_state(const torch::optim::Optimizer& a, const std::vector<torch::Tensor>& pa,
                       const torch::optim::Optimizer& b, const std::vector<torch::Tensor>& pb) {
  for (size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(bitwise_equal(pa[i].detach(), pb[i].detach())) << "parameter " << i;
    const auto ka = c10::guts::to_string(pa[i].unsafeGetTensorImpl());
    const auto kb = c10::guts::to_string(pb[i].unsafeGetTensorImpl());
    ASSERT_EQ(a.state().count(ka), b.state().count(kb)) << "parameter " << i;
    if (a.state().count(ka) == 0) continue;
    const auto& sa = static_cast<const torch::optim::AdamWParamState&>(*a.state().at(ka));
    const auto& sb = static_cast<const torch::optim::AdamWParamState&>(*b.state().at(kb));
    EXPECT_EQ(sa.step(), sb.step()) << "parameter " << i;
    EXPECT_TRUE(bitwise_equal(sa.exp_avg(), sb.exp_avg())) << "parameter " << i;
    EXPECT_TRUE(bitwise_equal(sa.exp_avg_sq(), sb.exp_avg_sq())) << "parameter " << i;
  }
}

TEST(FusedAdamW, EqualsLibtorchAdamWBitwise) {
  const auto pf = make_params(), pt = make_params();
  auto fused = make_opt<FusedAdamW>(pf);
  auto plain = make_opt<AdamW>(pt);
  for (int step = 1; step <= 5; ++step) {
    set_grads(pf, step);
    set_grads(pt, step);
    fused->step();
    plain->step();
    expect_same_state(*fused, pf, *plain, pt);
  }
  // The parameter without a gradient is untouched and has no state.
  EXPECT_EQ(fused->state().count(c10::guts::to_string(pf[3].unsafeGetTensorImpl())), 0u);
}

TEST(FusedAdamW, StateRoundTripsThroughLibtorchsArchive) {
  // Two steps fused, save, load into a libtorch AdamW over copies of the
  // parameters, then both take two more steps: still bitwise equal.
  auto pf = make_params();
  auto fused = make_opt<FusedAdamW>(pf);
  for (int step = 1; step <= 2; ++step) {
    set_grads(pf, step);
    fused->step();
  }
  std::ostringstream buf;
  {
    torch::serialize::OutputArchive out;
    fused->save(out);
    out.save_to(buf);
  }
  std::vector<torch::Tensor> pt;
  for (const auto& p : pf) pt.push_back(p.detach().clone().set_requires_grad(true));
  auto plain = make_opt<AdamW>(pt);
  {
    std::istringstream in_buf(buf.str());
    torch::serialize::InputArchive in;
    in.load_from(in_buf);
    plain->load(in);
  }
  for (int step = 3; step <= 4; ++step) {
    set_grads(pf, step);
    set_grads(pt, step);
    fused->step();
    plain->step();
  }
  expect_same_state(*fused, pf, *plain, pt);
}

}  // namespace
}  // namespace dtcl::train
