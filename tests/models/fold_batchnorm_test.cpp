// Folded BatchNorm: the folded weights of a hand-worked conv + BN, and the
// folded ResNet / DTCLMapper inference path against the unfolded modules
// (float32 NCHW and channels-last to round-off, bfloat16 to its precision).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "core/cpu_features.h"
#include "core/error.h"
#include "data/data_config.h"
#include "model_test_util.h"
#include "models/fold_batchnorm.h"
#include "models/inference_mode.h"
#include "models/resnet.h"
#include "test_paths.h"

namespace dtcl::models {
namespace {

namespace nn = torch::nn;

/// Non-trivial running statistics and affine parameters in every BN, as a
/// trained network has (fresh ones are the identity map).
void randomise_batchnorms(nn::Module& m) {
  torch::NoGradGuard ng;
  for (auto& sub : m.modules(false)) {
    if (auto* bn = sub->as<nn::BatchNorm2dImpl>()) {
      bn->running_mean.normal_(0.0, 0.2);
      bn->running_var.uniform_(0.5, 2.0);
      bn->weight.uniform_(0.5, 1.5);
      bn->bias.normal_(0.0, 0.2);
    }
  }
}

double max_rel_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max()).item<double>();
}

TEST(FoldBatchNorm, HandWorkedOneByOneConv) {
  // conv 1 -> 2 channels, weights 2 and 3; BN eps 1, var 3 and 8 (√4 = 2,
  // √9 = 3), γ 4 and 6 → scale s = 2 and 2; μ 1 and −1, β 0.5 and −0.5.
  // W' = W·s = 4, 6;  b' = (0 − μ)·s + β = −1.5, 1.5.
  nn::Conv2d conv(nn::Conv2dOptions(1, 2, 1).bias(false));
  nn::BatchNorm2d bn(nn::BatchNorm2dOptions(2).eps(1.0));
  {
    torch::NoGradGuard ng;
    conv->weight.copy_(torch::tensor({2.0f, 3.0f}).view({2, 1, 1, 1}));
    bn->running_var.copy_(torch::tensor({3.0f, 8.0f}));
    bn->running_mean.copy_(torch::tensor({1.0f, -1.0f}));
    bn->weight.copy_(torch::tensor({4.0f, 6.0f}));
    bn->bias.copy_(torch::tensor({0.5f, -0.5f}));
  }
  const FoldedConv f = fold_conv_bn(*conv, *bn, {});
  EXPECT_TRUE(torch::equal(f.weight().flatten(), torch::tensor({4.0f, 6.0f})));
  EXPECT_TRUE(torch::equal(f.bias(), torch::tensor({-1.5f, 1.5f})));
  // x = 1: conv → 2, 3; BN → (2 − 1)·2 + 0.5 = 2.5, (3 + 1)·2 − 0.5 = 7.5.
  const auto y = f.forward(torch::ones({1, 1, 1, 1}));
  EXPECT_TRUE(torch::allclose(y.flatten(), torch::tensor({2.5f, 7.5f})));
  bn->eval();
  EXPECT_TRUE(torch::allclose(bn(conv(torch::ones({1, 1, 1, 1}))).flatten(), y.flatten()));
}

TEST(FoldBatchNorm, ConvBiasIsScaledToo) {
  nn::Conv2d conv(nn::Conv2dOptions(3, 4, 3).padding(1).stride(2));
  nn::BatchNorm2d bn(4);
  randomise_batchnorms(*bn);
  bn->eval();
  const auto x = torch::randn({2, 3, 9, 7});
  const auto ref = bn(conv(x));
  const auto y = fold_conv_bn(*conv, *bn, {}).forward(x);
  EXPECT_EQ(y.sizes(), ref.sizes());
  EXPECT_LT(max_rel_diff(y, ref), 1e-5);
}

TEST(FoldBatchNorm, RejectsAMismatchedBatchNorm) {
  nn::Conv2d conv(nn::Conv2dOptions(3, 4, 1));
  nn::BatchNorm2d bn(5);
  EXPECT_THROW(fold_conv_bn(*conv, *bn, {}), c10::Error);
}

class FoldedResNet : public ::testing::TestWithParam<int> {};

TEST_P(FoldedResNet, MatchesTheUnfoldedNetwork) {
  torch::manual_seed(3);
  ResNet net(ResNetOptions(GetParam()).base_width(16).out_indices({1, 3}).norm_eval(true));
  randomise_batchnorms(*net);
  net->eval();
  torch::NoGradGuard ng;
  const auto x = torch::randn({2, 3, 96, 128});
  const auto ref = net->forward(x);
  for (const bool channels_last : {false, true}) {
    FoldOptions o;
    o.channels_last = channels_last;
    net->fold_batchnorm(o);
    ASSERT_TRUE(net->folded());
    const auto y = net->forward(x);
    ASSERT_EQ(y.size(), ref.size());
    for (size_t i = 0; i < y.size(); ++i) {
      EXPECT_EQ(y[i].sizes(), ref[i].sizes());
      EXPECT_EQ(y[i].scalar_type(), torch::kFloat);
      EXPECT_TRUE(y[i].is_contiguous());
      EXPECT_LT(max_rel_diff(y[i], ref[i]), 1e-4) << "output " << i << " cl " << channels_last;
    }
  }
  // bf16 keeps 8 significant bits: ~0.4 % per rounding, a few % after ~50 layers.
  FoldOptions bf;
  bf.channels_last = true;
  bf.dtype = torch::kBFloat16;
  net->fold_batchnorm(bf);
  const auto y = net->forward(x);
  for (size_t i = 0; i < y.size(); ++i) {
    EXPECT_EQ(y[i].scalar_type(), torch::kFloat);
    EXPECT_LT(max_rel_diff(y[i], ref[i]), 0.1) << "bf16 output " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Depths, FoldedResNet, ::testing::Values(18, 50));

TEST(FoldBatchNorm, TrainModeDropsTheFoldAndFoldNeedsEvalMode) {
  ResNet net(ResNetOptions(18).base_width(8));
  EXPECT_THROW(net->fold_batchnorm({}), c10::Error);  // training mode
  net->eval();
  net->fold_batchnorm({});
  EXPECT_TRUE(net->folded());
  net->train();
  EXPECT_FALSE(net->folded());
}

/// MapTR's backbone in training (train mode, norm_eval, frozen stem +
/// layer1): a forward + backward of sum(out · r).
struct TrainStep {
  std::vector<torch::Tensor> out;
  std::map<std::string, torch::Tensor> grads;  ///< by parameter name; undefined if none
};

TrainStep train_step(ResNet& net, const torch::Tensor& x) {
  net->train();
  TrainStep s;
  s.out = net->forward(x);
  torch::Tensor loss = torch::zeros({});
  for (const auto& y : s.out) {
    loss = loss + (y * torch::arange(y.numel(), y.options()).view(y.sizes()).cos()).sum();
  }
  loss.backward();
  for (const auto& p : net->named_parameters()) {
    s.grads[p.key()] = p.value().grad().defined() ? p.value().grad().clone() : torch::Tensor();
  }
  return s;
}

class FrozenBnTraining : public ::testing::TestWithParam<int> {};

// The training fold of frozen BNs: the same parameters (names, shapes), the
// same outputs and gradients as conv then BN, to float rounding; a stage that
// is not frozen gets none of its gradients dropped or invented.
TEST_P(FrozenBnTraining, FoldedForwardAndGradientsMatchConvThenBn) {
  const int frozen_stages = GetParam();
  const auto opts = [&](bool fold) {
    return ResNetOptions(18)
        .base_width(8)
        .out_indices({1, 3})
        .norm_eval(true)
        .frozen_stages(frozen_stages)
        .fold_frozen_batchnorm(fold);
  };
  torch::manual_seed(5);
  ResNet plain(opts(false));
  randomise_batchnorms(*plain);
  ResNet folded(opts(true));
  {
    torch::NoGradGuard ng;
    const auto src = plain->named_parameters();
    const auto dst = folded->named_parameters();
    ASSERT_EQ(src.keys(), dst.keys());
    for (const auto& p : src) {
      ASSERT_EQ(dst[p.key()].sizes(), p.value().sizes()) << p.key();
      dst[p.key()].copy_(p.value());
    }
    for (const auto& b : plain->named_buffers()) folded->named_buffers()[b.key()].copy_(b.value());
  }
  const auto x = torch::randn({2, 3, 64, 96});
  const TrainStep ref = train_step(plain, x);
  const TrainStep got = train_step(folded, x);
  ASSERT_EQ(got.out.size(), ref.out.size());
  for (size_t i = 0; i < ref.out.size(); ++i) {
    EXPECT_TRUE(got.out[i].is_contiguous());
    EXPECT_LT(max_rel_diff(got.out[i], ref.out[i]), 1e-5) << "output " << i;
  }
  int trained = 0;
  for (const auto& [name, g] : ref.grads) {
    ASSERT_EQ(got.grads.at(name).defined(), g.defined()) << name;
    if (!g.defined()) continue;
    ++trained;
    EXPECT_LT(max_rel_diff(got.grads.at(name), g), 1e-4) << name;
  }
  // Frozen BN affine parameters have no gradient; the conv weights after the
  // frozen stages do (layer2.0.conv1 .. layer4).
  EXPECT_GT(trained, 10);
  EXPECT_FALSE(ref.grads.at("layer4.0.bn1.weight").defined());
  EXPECT_TRUE(ref.grads.at("layer4.0.conv1.weight").defined());
  // Running statistics stay untouched by either (norm_eval).
  EXPECT_TRUE(torch::equal(folded->named_buffers()["layer3.1.bn2.running_mean"],
                           plain->named_buffers()["layer3.1.bn2.running_mean"]));
}

INSTANTIATE_TEST_SUITE_P(FrozenStages, FrozenBnTraining, ::testing::Values(-1, 1));

// A BN that trains (norm_eval off) is left as conv then BN: batch statistics,
// running statistics updated — the option changes nothing there.
TEST(FrozenBnTraining, TrainingBatchNormIsNotFolded) {
  torch::manual_seed(6);
  ResNet a(ResNetOptions(18).base_width(8).fold_frozen_batchnorm(true));
  ResNet b(ResNetOptions(18).base_width(8).fold_frozen_batchnorm(false));
  {
    torch::NoGradGuard ng;
    const auto src = b->named_parameters();
    for (const auto& p : a->named_parameters()) p.value().copy_(src[p.key()]);
  }
  const auto x = torch::randn({2, 3, 64, 96});
  const TrainStep ta = train_step(a, x);
  const TrainStep tb = train_step(b, x);
  EXPECT_TRUE(torch::equal(ta.out[0], tb.out[0]));
  EXPECT_TRUE(torch::equal(a->named_buffers()["layer1.0.bn1.running_mean"],
                           b->named_buffers()["layer1.0.bn1.running_mean"]));
}

ModelConfig tiny_vppsm_config() { return test_util::tiny_model_config(); }

TEST(InferenceMode, PreparedModelMatchesTheEvalModel) {
  torch::manual_seed(5);
  data::DataConfig d;
  d.bev_h = 16;
  d.bev_w = 8;
  d.cameras = {"CAM_FRONT", "CAM_BACK"};
  const ModelConfig m = tiny_vppsm_config();
  m.validate(config::Key("model"));
  auto net = build_model(m, data::model_data_spec(d));
  randomise_batchnorms(*net);
  net->eval();
  torch::NoGradGuard ng;
  const auto frame = test_util::make_frame(1, 2, 64, 96);
  const auto ref = net->forward(frame, {});
  prepare_inference(*net, {}, torch::kCPU);  // fold, channels-last, fp32
  EXPECT_TRUE(net->backbone->folded());
  EXPECT_TRUE(net->vppsm->trunk->folded());
  const auto y = net->forward(frame, {});
  EXPECT_LT(max_rel_diff(y.bev, ref.bev), 1e-4);
  EXPECT_LT((y.points - ref.points).abs().max().item<double>(), 1e-4);
  EXPECT_LT((y.cls_logits - ref.cls_logits).abs().max().item<double>(), 1e-3);
  // Preparing again without the fold goes back to the unfolded path (bench
  // --variants prepares one model several ways): outputs equal the plain
  // eval model's exactly.
  InferenceOptions unfolded;
  unfolded.fold_batchnorm = false;
  prepare_inference(*net, unfolded, torch::kCPU);
  EXPECT_FALSE(net->backbone->folded());
  EXPECT_FALSE(net->vppsm->trunk->folded());
  EXPECT_TRUE(torch::equal(net->forward(frame, {}).points, ref.points));
  net->train();
  EXPECT_FALSE(net->backbone->folded());
}

TEST(InferenceMode, OptionErrorsNameTheFlag) {
  EXPECT_EQ(parse_precision("bf16", "--precision"), Precision::kBf16);
  EXPECT_EQ(parse_precision("fp32", "--precision"), Precision::kFp32);
  DTCL_EXPECT_THROW_TYPE_CONTAINS(parse_precision("fp16", "--precision"), dtcl::Error,
                                  "--precision");
  InferenceOptions o;
  o.precision = Precision::kBf16;
  o.fold_batchnorm = false;
  data::DataConfig d;
  d.bev_h = 16;
  d.bev_w = 8;
  d.cameras = {"CAM_FRONT"};
  auto net = build_model(tiny_vppsm_config(), data::model_data_spec(d));
  DTCL_EXPECT_THROW_TYPE_CONTAINS(prepare_inference(*net, o, torch::kCPU), dtcl::Error,
                                  "--no-fold");
  if (!cpu_has_flag("avx512_bf16")) {
    o.fold_batchnorm = true;
    DTCL_EXPECT_THROW_TYPE_CONTAINS(prepare_inference(*net, o, torch::kCPU), dtcl::Error,
                                    "avx512_bf16");
  }
  EXPECT_EQ(describe({}), "BN folded, channels-last, fp32");
}

}  // namespace
}  // namespace dtcl::models
