// MapTRv2's auxiliary segmentation heads: the module (layers, shapes,
// PyTorch's default init bounds, a finite-difference check of every
// parameter's gradient) and DTCLMapper's wiring (built only when
// model.aux_seg asks, registered after every other module, run in training
// forwards only, the perspective head on the last FPN level).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "data/data_config.h"
#include "model_test_util.h"
#include "models/dtcl_mapper.h"
#include "models/seg_head.h"

namespace dtcl::models {
namespace {

using Sizes = std::vector<int64_t>;

TEST(SegHead, LayersShapesAndDefaultInit) {
  torch::manual_seed(3);
  SegHead h(SegHeadOptions(16, 1));
  EXPECT_EQ(h->conv1->weight.sizes(), (Sizes{16, 16, 3, 3}));
  EXPECT_FALSE(h->conv1->bias.defined());  // MapTRv2: bias=False
  EXPECT_EQ(h->conv2->weight.sizes(), (Sizes{1, 16, 1, 1}));
  EXPECT_EQ(h->conv2->bias.sizes(), (Sizes{1}));
  // kaiming_uniform(a = sqrt 5) bound = 1 / sqrt(fan_in); bias the same.
  EXPECT_LE(h->conv1->weight.abs().max().item<double>(), 1.0 / std::sqrt(16.0 * 9) + 1e-7);
  EXPECT_LE(h->conv2->weight.abs().max().item<double>(), 1.0 / std::sqrt(16.0) + 1e-7);
  EXPECT_LE(h->conv2->bias.abs().max().item<double>(), 1.0 / std::sqrt(16.0) + 1e-7);
  EXPECT_EQ(h->forward(torch::randn({2, 16, 5, 7})).sizes(), (Sizes{2, 1, 5, 7}));
  EXPECT_THROW(h->forward(torch::randn({2, 8, 5, 7})), c10::Error);
}

TEST(SegHead, EveryParameterGradientMatchesFiniteDifferences) {
  torch::manual_seed(4);
  SegHead h(SegHeadOptions(4, 2));
  h->to(torch::kDouble);
  const auto x = torch::randn({1, 4, 3, 5}, torch::kDouble);
  const auto w = torch::randn({1, 2, 3, 5}, torch::kDouble);
  auto loss = [&] { return (h->forward(x) * w).sum(); };
  loss().backward();
  for (const auto& p : h->named_parameters()) {
    auto& t = p.value();
    const auto g = t.grad().clone();
    auto flat = t.detach().view(-1);
    for (int64_t i = 0; i < flat.numel(); i += std::max<int64_t>(1, flat.numel() / 7)) {
      torch::NoGradGuard ng;
      const double v = flat[i].item<double>(), eps = 1e-6;
      flat[i] = v + eps;
      const double up = loss().item<double>();
      flat[i] = v - eps;
      const double down = loss().item<double>();
      flat[i] = v;
      EXPECT_NEAR(g.view(-1)[i].item<double>(), (up - down) / (2 * eps), 1e-6)
          << p.key() << " " << i;
    }
  }
}

TEST(DTCLMapper, AuxSegHeadsAreTrainingOnlyOutputs) {
  data::DataConfig d;
  d.bev_h = 16;
  d.bev_w = 8;
  d.cameras = {"CAM_FRONT", "CAM_BACK"};
  auto m = test_util::tiny_model_config();
  m.view_transformer.kind = ViewTransformerKind::kLss;
  torch::manual_seed(0);
  auto plain = build_model(m, data::model_data_spec(d));
  m.aux_seg.bev = m.aux_seg.pv = true;
  torch::manual_seed(0);
  auto net = build_model(m, data::model_data_spec(d));
  // Registered last: every other parameter keeps its name, order and seeded value.
  const auto a = plain->named_parameters(), b = net->named_parameters();
  ASSERT_EQ(b.size(), a.size() + 6);  // 2 heads x (conv1.weight, conv2.weight, conv2.bias)
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].key(), b[i].key());
    EXPECT_TRUE(torch::equal(a[i].value(), b[i].value())) << a[i].key();
  }
  EXPECT_EQ(b[a.size()].key(), "seg_head.conv1.weight");
  EXPECT_EQ(b[a.size() + 2].key(), "seg_head.conv2.bias");
  EXPECT_EQ(b[a.size() + 3].key(), "pv_seg_head.conv1.weight");

  net->train();
  const auto frame = test_util::make_frame(2, 2, 64, 96);
  const auto p = net->forward(frame);
  EXPECT_EQ(p.seg.sizes(), (Sizes{2, 1, 16, 8}));
  EXPECT_EQ(p.pv_seg.sizes(), (Sizes{2, 2, 1, 2, 3}));  // 64 x 96 at stride 32
  // The BEV head reads the BEV features, the perspective head only the images.
  EXPECT_TRUE(torch::allclose(p.seg, net->seg_head->forward(p.bev)));
  (p.seg.sum() + p.pv_seg.sum()).backward();
  for (const auto& q : net->seg_head->parameters()) EXPECT_TRUE(q.grad().defined());
  for (const auto& q : net->pv_seg_head->parameters()) EXPECT_TRUE(q.grad().defined());
  EXPECT_GT(net->neck->parameters()[0].grad().abs().sum().item<double>(), 0.0);

  net->eval();
  torch::NoGradGuard ng;
  const auto e = net->forward(frame);
  EXPECT_FALSE(e.seg.defined());
  EXPECT_FALSE(e.pv_seg.defined());
}

}  // namespace
}  // namespace dtcl::models
