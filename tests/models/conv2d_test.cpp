// models::Conv2d and the networks built from it follow the thread's
// convolution algorithm: outside a Winograd scope exactly torch::nn::Conv2d
// (values, parameter names), inside it the Winograd result (close to direct,
// not equal) with gradients to the same parameters; the frozen-BN fold of a
// ResNet follows it too.
#include "models/conv2d.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "models/resnet.h"
#include "ops/conv2d.h"

namespace dtcl::models {
namespace {

namespace nn = torch::nn;
using ops::ConvAlgorithm;
using ops::ConvAlgorithmScope;

bool have_winograd() {
  return ops::winograd_available(torch::zeros({1, 16, 8, 8}), torch::zeros({16, 16, 3, 3}),
                                 torch::Tensor(), {1, 1});
}

double rel_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).norm() / b.norm()).item<double>();
}

TEST(Conv2dModule, DirectOutsideAScopeWinogradInside) {
  torch::manual_seed(0);
  Conv2d conv(nn::Conv2dOptions(32, 48, 3).padding(1));
  const auto names = conv->named_parameters().keys();
  EXPECT_EQ(names, (std::vector<std::string>{"weight", "bias"}));
  const torch::Tensor x = torch::randn({2, 32, 14, 10});
  const torch::Tensor direct = conv->nn::Conv2dImpl::forward(x);
  EXPECT_TRUE(torch::equal(conv(x), direct));
  if (!have_winograd()) GTEST_SKIP() << "oneDNN has no Winograd kernels on this CPU (AVX-512)";
  const ConvAlgorithmScope winograd(ConvAlgorithm::kWinograd);
  const torch::Tensor y = conv(x);
  EXPECT_FALSE(torch::equal(y, direct));
  EXPECT_LT(rel_diff(y, direct), 5e-6);
  y.sum().backward();
  ASSERT_TRUE(conv->weight.grad().defined());
  ASSERT_TRUE(conv->bias.grad().defined());
  // d(sum y)/db = the number of output pixels per channel.
  EXPECT_TRUE(torch::allclose(conv->bias.grad(), torch::full({48}, 2.0 * 14 * 10)));
}

TEST(Conv2dModule, StridedLayersRunTheDirectForwardInsideTheScope) {
  torch::manual_seed(1);
  Conv2d conv(nn::Conv2dOptions(32, 32, 3).stride(2).padding(1).bias(false));
  const torch::Tensor x = torch::randn({1, 32, 12, 12});
  const torch::Tensor direct = conv->nn::Conv2dImpl::forward(x);
  direct.square().sum().backward();
  const torch::Tensor direct_grad = conv->weight.grad().clone();
  conv->weight.mutable_grad().zero_();
  const ConvAlgorithmScope winograd(ConvAlgorithm::kWinograd);
  const torch::Tensor y = conv(x);
  // The forward is oneDNN's direct kernel (called as the folded convs call
  // it); only the weight gradient's summation order changes.
  EXPECT_TRUE(torch::equal(y, ops::conv2d_direct(x, conv->weight, {}, {2, 2}, {1, 1}, {1, 1}, 1)));
  EXPECT_LT(rel_diff(y, direct), 1e-6);
  y.square().sum().backward();
  EXPECT_LT(rel_diff(conv->weight.grad(), direct_grad), 5e-6);
}

TEST(Conv2dModule, FrozenBatchNormResNetFollowsTheScope) {
  if (!have_winograd()) GTEST_SKIP() << "oneDNN has no Winograd kernels on this CPU (AVX-512)";
  torch::manual_seed(2);
  ResNet net(ResNetOptions(18)
                 .base_width(16)
                 .num_stages(2)
                 .out_indices({1})
                 .norm_eval(true)
                 .frozen_stages(1)
                 .fold_frozen_batchnorm(true));
  net->train();
  const torch::Tensor x = torch::randn({1, 3, 64, 64});
  const torch::Tensor direct = net->forward(x)[0];
  torch::Tensor wino;
  {
    const ConvAlgorithmScope winograd(ConvAlgorithm::kWinograd);
    wino = net->forward(x)[0];
  }
  EXPECT_FALSE(torch::equal(wino, direct));
  EXPECT_LT(rel_diff(wino, direct), 2e-5);
  // The trainable stage's 3×3 weights get their gradient through Winograd.
  wino.sum().backward();
  auto* block = net->layers[1][0]->as<ResNetBlock>();
  ASSERT_NE(block, nullptr);
  ASSERT_TRUE(block->conv2->weight.grad().defined());
  EXPECT_GT(block->conv2->weight.grad().abs().sum().item<double>(), 0.0);
}

}  // namespace
}  // namespace dtcl::models
