// ResNet / FPN shapes, frozen stages, and parity with torchvision through a
// `.pth` written by tools/make_resnet_pth.py (regenerated in the test run
// when /usr/bin/python3 has torchvision).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <fstream>
#include <iterator>

#include "core/error.h"
#include "models/fpn.h"
#include "models/resnet.h"
#include "models/state_dict_io.h"
#include "test_paths.h"

namespace dtcl::models {
namespace {

torch::Tensor load_tensor(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return torch::pickle_load(bytes).toTensor();
}

bool have_torchvision() {
  return std::system("/usr/bin/python3 -c 'import torchvision' >/dev/null 2>&1") == 0;
}

TEST(ResNet, ParameterNamesFollowTorchvision) {
  ResNet r18(ResNetOptions(18));
  auto params = r18->named_parameters();
  EXPECT_NE(params.find("layer1.0.conv1.weight"), nullptr);
  EXPECT_NE(params.find("layer2.0.downsample.0.weight"), nullptr);
  EXPECT_NE(params.find("layer4.1.bn2.bias"), nullptr);
  EXPECT_EQ(params.find("layer1.0.conv3.weight"), nullptr);
  // torchvision resnet18 without fc: 11,176,512 parameters.
  int64_t n = 0;
  for (const auto& p : r18->parameters()) n += p.numel();
  EXPECT_EQ(n, 11176512);
  ResNet r50(ResNetOptions(50));
  n = 0;
  for (const auto& p : r50->parameters()) n += p.numel();
  EXPECT_EQ(n, 23508032);  // torchvision resnet50 (25,557,032) minus fc (2,049,000)
  EXPECT_NE(r50->named_buffers().find("layer3.5.bn3.running_var"), nullptr);
}

TEST(ResNet, ShapesAndStrides) {
  ResNet net(ResNetOptions(18).base_width(8).out_indices({1, 2, 3}));
  auto out = net->forward(torch::randn({2, 3, 64, 96}));
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].sizes(), (std::vector<int64_t>{2, 16, 8, 12}));
  EXPECT_EQ(out[2].sizes(), (std::vector<int64_t>{2, 64, 2, 3}));
  EXPECT_EQ(net->out_channels(), (std::vector<int64_t>{16, 32, 64}));
  Fpn fpn(FpnOptions(net->out_channels(), 32).num_outs(4));
  auto f = fpn->forward(out);
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f[0].sizes(), (std::vector<int64_t>{2, 32, 8, 12}));
  EXPECT_EQ(f[3].sizes(), (std::vector<int64_t>{2, 32, 1, 2}));
}

TEST(ResNet, FrozenStagesAndNormEval) {
  ResNet net(ResNetOptions(18).base_width(8).frozen_stages(1).norm_eval(true));
  net->train();
  EXPECT_FALSE(net->conv1->weight.requires_grad());
  EXPECT_FALSE(net->layers[0]->parameters()[0].requires_grad());
  EXPECT_TRUE(net->layers[1]->parameters()[0].requires_grad());
  EXPECT_FALSE(net->bn1->weight.requires_grad());
  // norm_eval: running stats stay put in train mode.
  auto before = net->layers[3]->named_buffers()["1.bn2.running_mean"].clone();
  net->forward(torch::randn({2, 3, 64, 64}) * 3 + 1);
  EXPECT_TRUE(torch::equal(before, net->layers[3]->named_buffers()["1.bn2.running_mean"]));
  ResNet plain(ResNetOptions(18).base_width(8));
  plain->train();
  auto b2 = plain->bn1->running_mean.clone();
  plain->forward(torch::randn({2, 3, 64, 64}) * 3 + 1);
  EXPECT_FALSE(torch::equal(b2, plain->bn1->running_mean));
}

TEST(ResNet, LoadErrorsNameTheKey) {
  auto dir = test::make_temp_dir("resnet_pth");
  ResNet net(ResNetOptions(18).base_width(4));
  DTCL_EXPECT_THROW_WITH(load_state_dict_file(*net, dir + "/none.pth"),
                         dir + "/none.pth: cannot open the state dict file");
}

void check_parity(const std::string& name, int depth) {
  if (!have_torchvision()) {
    GTEST_SKIP() << "/usr/bin/python3 has no torchvision; cannot write " << name << ".pth";
  }
  auto dir = test::make_temp_dir("resnet_parity");
  const std::string cmd =
      "/usr/bin/python3 " + test::source_dir() + "/tools/make_resnet_pth.py " + dir + " " + name;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ResNet net{ResNetOptions(depth)};
  auto report = load_state_dict_file(*net, dir + "/" + name + ".pth", {"fc."});
  EXPECT_EQ(report.skipped.size(), 2u);  // fc.weight, fc.bias
  net->eval();
  auto x = load_tensor(dir + "/" + name + "_input.pt");  // plain tensors: pickle_load works
  auto expected = load_tensor(dir + "/" + name + "_output.pt");
  auto expected64 = load_tensor(dir + "/" + name + "_output_f64.pt");
  ASSERT_EQ(expected64.scalar_type(), torch::kDouble);
  torch::NoGradGuard ng;
  auto y = net->forward(x)[0];
  ASSERT_EQ(y.sizes(), expected.sizes());
  // float32 against float32: the rounding grows with depth and with the output
  // scale (ResNet-50's layer4 reaches ~1.2e3 with these weights, and
  // torchvision's own float32 result is ~1.3e-3 from its float64 one, ~1e-6
  // relative), so compare relative to the output's magnitude.
  const double scale = expected.abs().max().item<double>();
  EXPECT_LT((y - expected).abs().max().item<double>(), 1e-5 * scale);
  // float64 on both sides: no rounding left to hide a real difference, 1e-4 absolute.
  net->to(torch::kDouble);
  auto y64 = net->forward(x.to(torch::kDouble))[0];
  EXPECT_LT((y64 - expected64).abs().max().item<double>(), 1e-4);
  // A file from another depth fails on the first differing key.
  ResNet other(ResNetOptions(depth == 18 ? 34 : 18));
  DTCL_EXPECT_THROW_CONTAINS(load_state_dict_file(*other, dir + "/" + name + ".pth", {"fc."}),
                             "key");
}

// stem_max_pool picks the faster layout; it must be max_pool2d bit for bit,
// ties included (the inputs are rounded to quarters), in the output, in the
// input gradient, and keep the input's layout.
TEST(ResNet, StemMaxPoolIsMaxPool2dBitForBitInEitherLayout) {
  for (const int64_t channels : {16, 64}) {
    for (const bool grad : {true, false}) {
      for (const bool channels_last : {false, true}) {
        torch::manual_seed(3);
        auto x0 = torch::round(torch::randn({3, channels, 17, 22}) * 4) / 4;
        if (channels_last) x0 = x0.contiguous(torch::MemoryFormat::ChannelsLast);
        const auto r = torch::randn({3, channels, 9, 11});
        auto a = x0.clone().set_requires_grad(grad);
        auto b = x0.clone().set_requires_grad(grad);
        const torch::AutoGradMode mode(grad);
        const auto ya = stem_max_pool(a);
        const auto yb = torch::max_pool2d(b, 3, 2, 1);
        const std::string what = "channels " + std::to_string(channels) +
                                 (grad ? ", autograd" : ", no autograd") +
                                 (channels_last ? ", channels-last input" : ", NCHW input");
        EXPECT_TRUE(torch::equal(ya, yb)) << what;
        EXPECT_EQ(ya.is_contiguous(), x0.is_contiguous()) << what;
        EXPECT_EQ(ya.is_contiguous(torch::MemoryFormat::ChannelsLast),
                  x0.is_contiguous(torch::MemoryFormat::ChannelsLast) && !x0.is_contiguous())
            << what;
        if (grad) {
          (ya * r).sum().backward();
          (yb * r).sum().backward();
          EXPECT_TRUE(torch::equal(a.grad(), b.grad())) << what;
          EXPECT_GT(a.grad().abs().sum().item<double>(), 0.0) << what;
        }
      }
    }
  }
}

TEST(ResNet, Resnet18PytorchParity) { check_parity("resnet18", 18); }
TEST(ResNet, Resnet50PytorchParity) { check_parity("resnet50", 50); }

}  // namespace
}  // namespace dtcl::models
