// The fast kernels on several threads: at::parallel_for must really split
// their ranges (the layer compiles with OpenMP), and the split must not move
// a single bit — every kernel gives the same output and gradients on 1 and
// on 2 threads, so a run's numbers do not depend on the thread count.
#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/types.h>

#include <functional>
#include <string>
#include <vector>

#include "ops/adamw_update.h"
#include "ops/bev_pool.h"
#include "ops/gkt_sample.h"
#include "ops/kernel_impl.h"
#include "ops/ms_deform_attn.h"
#include "ops/polyline_raster.h"
#include "ops/soft_union.h"

namespace dtcl::ops {
namespace {

/// Restores the intra-op thread count on scope exit.
class ThreadCount {
 public:
  explicit ThreadCount(int n) : saved_(at::get_num_threads()) { at::set_num_threads(n); }
  ~ThreadCount() { at::set_num_threads(saved_); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  int saved_;
};

at::Tensor leaf(const at::Tensor& t) { return t.detach().clone().set_requires_grad(true); }

/// The output, then the gradient of every leaf, of sum(out · r) for a fixed r.
std::vector<at::Tensor> forward_backward(const at::Tensor& out,
                                         const std::vector<at::Tensor>& leaves) {
  at::manual_seed(11);
  (out * at::randn_like(out)).sum().backward();
  std::vector<at::Tensor> all{out.detach()};
  for (const auto& l : leaves) all.push_back(l.grad());
  return all;
}

/// Each case builds its inputs from a fixed seed and runs its kernel once.
using Case = std::function<std::vector<at::Tensor>()>;

std::vector<std::pair<std::string, Case>> cases() {
  std::vector<std::pair<std::string, Case>> c;
  c.emplace_back("ms_deform_attn", [] {
    at::manual_seed(1);
    // Two levels, points partly off the map, some zero weights.
    const auto shapes = at::tensor({12, 9, 6, 5}, at::kLong).view({2, 2});
    const auto starts = at::tensor({0, 108}, at::kLong);
    auto value = leaf(at::randn({3, 138, 4, 8}));
    auto loc = leaf(at::rand({3, 200, 4, 2, 4, 2}) * 1.3 - 0.15);
    auto w = at::rand({3, 200, 4, 2, 4});
    w.masked_fill_(w < 0.1, 0);
    w = leaf(w);
    return forward_backward(ms_deform_attn(value, shapes, starts, loc, w, KernelImpl::kFast),
                            {value, loc, w});
  });
  c.emplace_back("gkt_sample", [] {
    at::manual_seed(2);
    const auto shapes = at::tensor({9, 13}, at::kLong).view({1, 2});
    const auto starts = at::zeros({1}, at::kLong);
    auto value = leaf(at::randn({4, 117, 2, 16}));
    const auto ref = at::rand({4, 150, 2, 2}) * 1.2 - 0.1;
    auto w = leaf(at::rand({4, 150, 2, 1, 15}));
    return forward_backward(
        gkt_sample(value, shapes, starts, ref, w, GktKernelSize{3, 5}, KernelImpl::kFast),
        {value, w});
  });
  c.emplace_back("bev_pool", [] {
    at::manual_seed(3);
    const int64_t n = 5000;
    auto feats = leaf(at::randn({n, 24}));
    const auto coords =
        at::stack({at::randint(-3, 43, {n}, at::kLong), at::randint(-3, 83, {n}, at::kLong),
                   at::zeros({n}, at::kLong), at::randint(0, 2, {n}, at::kLong)},
                  1);
    return forward_backward(bev_pool(feats, coords, BevPoolGrid{2, 1, 40, 80}, KernelImpl::kFast),
                            {feats});
  });
  c.emplace_back("bev_pool_depth", [] {
    at::manual_seed(4);
    const int64_t m = 2, d = 10, h = 6, w = 8, n = m * d * h * w;
    auto depth = leaf(at::rand({m, d, h, w}));
    auto context = leaf(at::randn({m, 24, h, w}));
    const auto coords =
        at::stack({at::randint(-3, 43, {n}, at::kLong), at::randint(-3, 83, {n}, at::kLong),
                   at::zeros({n}, at::kLong), at::zeros({n}, at::kLong)},
                  1);
    return forward_backward(
        bev_pool_depth(depth, context, coords, BevPoolGrid{1, 1, 40, 80}, KernelImpl::kFast),
        {depth, context});
  });
  c.emplace_back("polyline_raster", [] {
    at::manual_seed(5);
    auto pts = leaf(at::rand({6, 7, 2}) * at::tensor({40.0f, 60.0f}));
    auto w = leaf(at::rand({6}));
    return forward_backward(
        polyline_raster(pts, w, PolylineRasterOptions{60, 40, 1.0, 3.0}, KernelImpl::kFast),
        {pts, w});
  });
  c.emplace_back("soft_union", [] {
    at::manual_seed(6);
    auto o = at::rand({5, 120, 90});
    o.masked_fill_(o < 0.6, 0.0f);
    o.masked_fill_(o > 0.97, 1.0f);
    auto occ = leaf(o);
    return forward_backward(soft_union(occ, KernelImpl::kFast), {occ});
  });
  c.emplace_back("adamw_update", [] {
    at::manual_seed(7);
    const int64_t n = 70001;  // more than two of the kernel's 2^15-element tasks
    auto p = at::randn({n}), g = at::randn({n}), m = at::randn({n}) * 0.1, v = at::rand({n}) * 0.01;
    AdamWStep s;
    s.weight_decay = 0.01;
    s.step = 3;
    torch::NoGradGuard ng;
    adamw_update(p, g, m, v, s, KernelImpl::kFast);
    return std::vector<at::Tensor>{p, m, v};
  });
  return c;
}

TEST(KernelThreads, ParallelForSpreadsOverTheIntraOpThreads) {
  {
    const ThreadCount two(2);
    EXPECT_EQ(kernel_threads(), 2)
        << "at::parallel_for ran on one thread: src/ops must compile with OpenMP (dtcl_openmp)";
  }
  const ThreadCount one(1);
  EXPECT_EQ(kernel_threads(), 1);
}

TEST(KernelThreads, EveryFastKernelIsBitwiseEqualOnOneAndTwoThreads) {
  for (const auto& [name, run] : cases()) {
    std::vector<at::Tensor> one, two;
    {
      const ThreadCount t(1);
      one = run();
    }
    {
      const ThreadCount t(2);
      two = run();
    }
    ASSERT_EQ(one.size(), two.size()) << name;
    for (size_t i = 0; i < one.size(); ++i) {
      ASSERT_TRUE(one[i].defined() && two[i].defined()) << name << " tensor " << i;
      EXPECT_TRUE(at::equal(one[i], two[i]))
          << name << " tensor " << i << ": max|1 thread − 2 threads| "
          << (one[i] - two[i]).abs().max().item<double>();
      EXPECT_GT(one[i].abs().sum().item<double>(), 0.0)
          << name << " tensor " << i << " is all zero";
    }
  }
}

}  // namespace
}  // namespace dtcl::ops
