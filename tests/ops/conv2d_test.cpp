// ops::conv2d: the per-thread algorithm scope, the Winograd shape rules, and
// the Winograd path against a float64 convolution in value and in every
// gradient (NCHW and NHWC, padding 0 and 1, with and without bias, each
// subset of inputs needing a gradient). Direct (outside a scope, or for a
// shape Winograd does not take) is bit for bit what ATen runs; Winograd is
// the same convolution to ~1e-6 relative (F(4×4, 3×3) rounds differently).
#include "ops/conv2d.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <string>
#include <vector>

namespace {

using dtcl::ops::conv2d_direct;
using dtcl::ops::conv2d_winograd;
using dtcl::ops::conv_algorithm;
using dtcl::ops::ConvAlgorithm;
using dtcl::ops::ConvAlgorithmScope;
using dtcl::ops::winograd_applies;
using dtcl::ops::winograd_available;

const std::vector<int64_t> k11{1, 1}, k22{2, 2}, k00{0, 0};

/// The machine's oneDNN has Winograd kernels (AVX-512) for a plain shape.
bool have_winograd() {
  return winograd_available(at::zeros({1, 16, 8, 8}), at::zeros({16, 16, 3, 3}), at::Tensor(), k11);
}

TEST(ConvAlgorithmScope, SetsAndRestoresThisThreadsAlgorithm) {
  EXPECT_EQ(conv_algorithm(), ConvAlgorithm::kDirect);
  {
    const ConvAlgorithmScope a(ConvAlgorithm::kWinograd);
    EXPECT_EQ(conv_algorithm(), ConvAlgorithm::kWinograd);
    {
      const ConvAlgorithmScope b(ConvAlgorithm::kDirect);
      EXPECT_EQ(conv_algorithm(), ConvAlgorithm::kDirect);
    }
    EXPECT_EQ(conv_algorithm(), ConvAlgorithm::kWinograd);
  }
  EXPECT_EQ(conv_algorithm(), ConvAlgorithm::kDirect);
  EXPECT_STREQ(dtcl::ops::to_string(ConvAlgorithm::kWinograd), "winograd");
}

TEST(ConvAlgorithmScope, RestoresOnException) {
  try {
    const ConvAlgorithmScope a(ConvAlgorithm::kWinograd);
    throw std::runtime_error("x");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(conv_algorithm(), ConvAlgorithm::kDirect);
}

TEST(WinogradApplies, ShapeRules) {
  const at::Tensor x = at::zeros({2, 32, 10, 12}), w = at::zeros({48, 32, 3, 3});
  EXPECT_TRUE(winograd_applies(x, w, k11, k11, k11, 1));
  EXPECT_TRUE(winograd_applies(x, w, k11, k00, k11, 1));
  EXPECT_FALSE(winograd_applies(x, w, k22, k11, k11, 1)) << "stride 2";
  EXPECT_FALSE(winograd_applies(x, w, k11, k22, k11, 1)) << "padding 2";
  EXPECT_FALSE(winograd_applies(x, w, k11, k11, k22, 1)) << "dilation 2";
  EXPECT_FALSE(winograd_applies(x, at::zeros({48, 16, 3, 3}), k11, k11, k11, 2)) << "groups";
  EXPECT_FALSE(winograd_applies(x, at::zeros({48, 32, 1, 1}), k11, k00, k11, 1)) << "1x1";
  EXPECT_FALSE(winograd_applies(x, at::zeros({48, 32, 5, 5}), k11, k11, k11, 1)) << "5x5";
  EXPECT_FALSE(
      winograd_applies(at::zeros({2, 3, 10, 12}), at::zeros({48, 3, 3, 3}), k11, k11, k11, 1))
      << "3 input channels";
  EXPECT_FALSE(winograd_applies(x, at::zeros({40, 32, 3, 3}), k11, k11, k11, 1))
      << "40 output channels";
  EXPECT_FALSE(winograd_applies(x.to(at::kBFloat16), w.to(at::kBFloat16), k11, k11, k11, 1))
      << "bfloat16";
  EXPECT_FALSE(winograd_applies(x.to(at::kDouble), w.to(at::kDouble), k11, k11, k11, 1))
      << "float64";
  EXPECT_FALSE(winograd_applies(at::zeros({2, 32, 1, 1}), w, k11, k00, k11, 1))
      << "input smaller than the kernel";
}

struct Result {
  at::Tensor y, gx, gw, gb;
};

/// y = conv(x, w, b) and the gradients of sum(y · r) for a fixed r.
Result run(const at::Tensor& x0, const at::Tensor& w0, const at::Tensor& b0,
           const std::vector<int64_t>& padding, bool winograd,
           const std::vector<bool>& wants = {true, true, true}) {
  const at::Tensor x = x0.detach().clone(at::MemoryFormat::Preserve).set_requires_grad(wants[0]);
  const at::Tensor w = w0.detach().clone().set_requires_grad(wants[1]);
  const at::Tensor b = b0.defined() ? b0.detach().clone().set_requires_grad(wants[2]) : b0;
  const at::Tensor y =
      winograd ? conv2d_winograd(x, w, b, padding) : at::conv2d(x, w, b, k11, padding, k11, 1);
  at::manual_seed(5);
  const at::Tensor r = at::randn(y.sizes(), y.options().dtype(at::kDouble)).to(y.scalar_type());
  std::vector<at::Tensor> inputs;
  for (const at::Tensor& t : {x, w, b}) {
    if (t.defined() && t.requires_grad()) inputs.push_back(t);
  }
  Result res{y.detach(), {}, {}, {}};
  if (inputs.empty()) return res;
  const auto grads = torch::autograd::grad({(y * r).sum()}, inputs);
  size_t i = 0;
  if (x.requires_grad()) res.gx = grads[i++];
  if (w.requires_grad()) res.gw = grads[i++];
  if (b.defined() && b.requires_grad()) res.gb = grads[i++];
  return res;
}

/// |a − r| ≤ 1e-5 · max|r| elementwise and the relative L2 error ≤ 5e-6
/// (measured ~1e-6 for F(4×4, 3×3); float32 direct gives ~1e-7).
void expect_close(const at::Tensor& a, const at::Tensor& ref64, const std::string& what) {
  ASSERT_TRUE(a.defined()) << what;
  ASSERT_EQ(a.sizes(), ref64.sizes()) << what;
  const at::Tensor d = a.to(at::kDouble) - ref64;
  const double scale = ref64.abs().max().item<double>();
  EXPECT_LT(d.abs().max().item<double>(), 1e-5 * scale) << what;
  EXPECT_LT(d.norm().item<double>(), 5e-6 * ref64.norm().item<double>()) << what;
}

TEST(WinogradConv2d, ValueAndGradientsMatchAFloat64Convolution) {
  if (!have_winograd()) GTEST_SKIP() << "oneDNN has no Winograd kernels on this CPU (AVX-512)";
  at::manual_seed(0);
  const at::Tensor x = at::randn({2, 32, 13, 18}).relu();  // odd sizes: partial 4×4 tiles
  const at::Tensor w = at::randn({48, 32, 3, 3}) * 0.1, b = at::randn({48});
  for (const bool channels_last : {false, true}) {
    const at::Tensor xs = channels_last ? x.contiguous(at::MemoryFormat::ChannelsLast) : x;
    for (const auto& padding : {k11, k00}) {
      for (const at::Tensor& bias : {b, at::Tensor()}) {
        const std::string what = std::string(channels_last ? "NHWC" : "NCHW") + " padding " +
                                 std::to_string(padding[0]) +
                                 (bias.defined() ? " bias" : " no bias");
        const Result f = run(xs, w, bias, padding, true);
        const Result r = run(x.to(at::kDouble), w.to(at::kDouble),
                             bias.defined() ? bias.to(at::kDouble) : bias, padding, false);
        expect_close(f.y, r.y, what + ": value");
        expect_close(f.gx, r.gx, what + ": d/dx");
        expect_close(f.gw, r.gw, what + ": d/dw");
        if (bias.defined()) expect_close(f.gb, r.gb, what + ": d/db");
        EXPECT_EQ(f.y.is_contiguous(at::MemoryFormat::ChannelsLast), channels_last)
            << what << ": the output keeps the input's memory format";
        EXPECT_EQ(f.gx.is_contiguous(at::MemoryFormat::ChannelsLast), channels_last) << what;
      }
    }
  }
}

TEST(WinogradConv2d, GradientsOnlyForTheInputsThatNeedThem) {
  if (!have_winograd()) GTEST_SKIP() << "oneDNN has no Winograd kernels on this CPU (AVX-512)";
  at::manual_seed(1);
  const at::Tensor x = at::randn({1, 16, 9, 11}), w = at::randn({32, 16, 3, 3}) * 0.1,
                   b = at::randn({32});
  const Result ref = run(x.to(at::kDouble), w.to(at::kDouble), b.to(at::kDouble), k11, false);
  // A frozen layer's input (no grad for x) and a frozen weight.
  const Result only_w = run(x, w, b, k11, true, {false, true, true});
  EXPECT_FALSE(only_w.gx.defined());
  expect_close(only_w.gw, ref.gw, "d/dw without d/dx");
  expect_close(only_w.gb, ref.gb, "d/db without d/dx");
  const Result only_x = run(x, w, b, k11, true, {true, false, false});
  expect_close(only_x.gx, ref.gx, "d/dx with a frozen weight and bias");
  EXPECT_FALSE(only_x.gw.defined());
  EXPECT_FALSE(only_x.gb.defined());
  // Nothing needs a gradient: a plain forward.
  const Result none = run(x, w, b, k11, true, {false, false, false});
  expect_close(none.y, ref.y, "no-grad value");
}

TEST(WinogradConv2d, DispatchRunsDirectOutsideTheScopeAndForOtherShapes) {
  at::manual_seed(2);
  const at::Tensor x = at::randn({2, 32, 12, 12}), w = at::randn({32, 32, 3, 3}) * 0.1;
  const at::Tensor direct = at::conv2d(x, w, at::Tensor(), k11, k11, k11, 1);
  // Outside a scope: exactly ATen's result.
  EXPECT_TRUE(at::equal(dtcl::ops::conv2d(x, w, at::Tensor(), k11, k11, k11, 1), direct));
  EXPECT_TRUE(at::equal(conv2d_direct(x, w, at::Tensor(), k11, k11, k11, 1), direct));
  const ConvAlgorithmScope winograd(ConvAlgorithm::kWinograd);
  // A stride-2 layer inside the scope still runs direct, bit for bit.
  EXPECT_TRUE(at::equal(dtcl::ops::conv2d(x, w, at::Tensor(), k22, k11, k11, 1),
                        at::conv2d(x, w, at::Tensor(), k22, k11, k11, 1)));
  // 3 input channels (the stem): the direct path.
  const at::Tensor x3 = at::randn({1, 3, 12, 12}), w3 = at::randn({16, 3, 3, 3});
  EXPECT_TRUE(at::equal(dtcl::ops::conv2d(x3, w3, at::Tensor(), k11, k11, k11, 1),
                        conv2d_direct(x3, w3, at::Tensor(), k11, k11, k11, 1)));
  if (!have_winograd()) return;
  // An eligible layer: Winograd, which rounds differently from direct but
  // stays within its tolerance.
  const at::Tensor y = dtcl::ops::conv2d(x, w, at::Tensor(), k11, k11, k11, 1);
  EXPECT_FALSE(at::equal(y, direct)) << "the scope did not switch the algorithm";
  expect_close(y, at::conv2d(x.to(at::kDouble), w.to(at::kDouble), at::Tensor(), k11, k11, k11, 1),
               "dispatched Winograd");
}

TEST(BlockedWeightGradConv2d, StrideTwoLayersMatchAFloat64Convolution) {
  at::manual_seed(3);
  const at::Tensor x = at::randn({2, 32, 15, 20}).relu(), w = at::randn({48, 32, 3, 3}) * 0.1,
                   b = at::randn({48});
  EXPECT_TRUE(dtcl::ops::blocked_weight_grad_applies(x, w, k22, k11, k11, 1));
  EXPECT_FALSE(dtcl::ops::blocked_weight_grad_applies(x, w, k11, k11, k11, 1)) << "stride 1";
  if (!dtcl::ops::blocked_weight_grad_available(x, w, b, k22, k11)) {
    GTEST_SKIP() << "oneDNN has no AVX-512 blocked kernels on this CPU";
  }
  for (const bool channels_last : {false, true}) {
    const at::Tensor xs = channels_last ? x.contiguous(at::MemoryFormat::ChannelsLast) : x;
    for (const at::Tensor& bias : {b, at::Tensor()}) {
      const std::string what =
          std::string(channels_last ? "NHWC" : "NCHW") + (bias.defined() ? " bias" : " no bias");
      const auto grads = [&](bool blocked, const at::Tensor& x0, const at::Tensor& w0,
                             const at::Tensor& b0) {
        const at::Tensor xv = x0.detach().clone(at::MemoryFormat::Preserve).set_requires_grad(true);
        const at::Tensor wv = w0.detach().clone().set_requires_grad(true);
        const at::Tensor bv = b0.defined() ? b0.detach().clone().set_requires_grad(true) : b0;
        const at::Tensor y = blocked ? dtcl::ops::conv2d_blocked_weight_grad(xv, wv, bv, k22, k11)
                                     : at::conv2d(xv, wv, bv, k22, k11, k11, 1);
        at::manual_seed(6);
        const at::Tensor r = at::randn(y.sizes(), y.options().dtype(at::kDouble)).to(y.dtype());
        (y * r).sum().backward();
        return Result{y.detach(), xv.grad(), wv.grad(), bv.defined() ? bv.grad() : at::Tensor()};
      };
      const Result f = grads(true, xs, w, bias);
      const Result r = grads(false, x.to(at::kDouble), w.to(at::kDouble),
                             bias.defined() ? bias.to(at::kDouble) : bias);
      // The forward is the direct convolution itself.
      EXPECT_TRUE(at::equal(f.y, conv2d_direct(xs, w, bias, k22, k11, k11, 1))) << what;
      expect_close(f.y, r.y, what + ": value");
      expect_close(f.gx, r.gx, what + ": d/dx");
      expect_close(f.gw, r.gw, what + ": d/dw");
      if (bias.defined()) expect_close(f.gb, r.gb, what + ": d/db");
    }
  }
  // Dispatched inside a Winograd scope.
  const ConvAlgorithmScope winograd(ConvAlgorithm::kWinograd);
  EXPECT_EQ(dtcl::ops::conv_path(x, w, b, k22, k11, k11, 1),
            dtcl::ops::ConvPath::kBlockedWeightGrad);
  EXPECT_EQ(dtcl::ops::conv_path(x, w, b, k11, k11, k11, 1), dtcl::ops::ConvPath::kWinograd);
}

TEST(WinogradConv2d, RejectsShapesItDoesNotTake) {
  try {
    conv2d_winograd(at::zeros({1, 3, 8, 8}), at::zeros({16, 3, 3, 3}), at::Tensor(), k11);
    FAIL() << "expected an error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("multiples of 16"), std::string::npos) << e.what();
  }
  if (!have_winograd()) return;
  try {
    conv2d_winograd(at::zeros({1, 16, 8, 8}), at::zeros({16, 16, 3, 3}), at::zeros({8}), k11);
    FAIL() << "expected an error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bias [16]"), std::string::npos) << e.what();
  }
}

}  // namespace
