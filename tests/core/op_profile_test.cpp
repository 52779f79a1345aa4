// OpProfile: convolution MACs from shapes, self vs inclusive time of nested
// ops, and the CPU-flag reader.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <sstream>

#include "core/cpu_features.h"
#include "core/op_profile.h"

namespace dtcl {
namespace {

TEST(ConvMacs, HandCountedShapes) {
  // 3x3 stride 1 pad 1 keeps 60x100: 6·256·60·100·256·9 MACs.
  EXPECT_DOUBLE_EQ(conv_macs({6, 256, 60, 100}, {256, 256, 3, 3}, {1}, {1}, {1}),
                   6.0 * 256 * 60 * 100 * 256 * 9);
  // ResNet stem: 7x7 stride 2 pad 3 on 480x800 → 240x400; 64·3·49 per pixel.
  EXPECT_DOUBLE_EQ(conv_macs({1, 3, 480, 800}, {64, 3, 7, 7}, {2, 2}, {3, 3}, {1, 1}),
                   240.0 * 400 * 64 * 3 * 49);
  // Grouped (C_in/groups = 2 in the weight), dilation 2, no padding: 10 − 4 = 6.
  EXPECT_DOUBLE_EQ(conv_macs({1, 8, 10, 10}, {8, 2, 3, 3}, {1}, {0}, {2}), 6.0 * 6 * 8 * 2 * 9);
}

TEST(OpProfile, CountsConvolutionsAndSplitsSelfTime) {
  torch::NoGradGuard ng;
  const auto x = torch::randn({1, 4, 16, 16});
  const auto w = torch::randn({8, 4, 3, 3});
  const auto a = torch::randn({64, 64});
  OpProfile prof;
  for (int i = 0; i < 3; ++i) at::conv2d(x, w, {}, 1, 1);
  // Called directly (the folded backbone's path): counted once as well.
  if (at::hasMKLDNN()) at::mkldnn_convolution(x, w, {}, {1, 1}, {1, 1}, {1, 1}, 1);
  at::mm(a, a);
  prof.stop();
  at::mm(a, a);  // after stop: not recorded
  EXPECT_DOUBLE_EQ(prof.conv_macs(), (at::hasMKLDNN() ? 4.0 : 3.0) * 16 * 16 * 8 * 4 * 9);
  const auto stats = prof.by_self_time();
  const OpStat* conv2d = nullptr;
  const OpStat* mm = nullptr;
  double self_sum = 0;
  for (const auto& s : stats) {
    self_sum += s.self_ms;
    EXPECT_LE(s.self_ms, s.total_ms + 1e-9) << s.name;
    if (s.name == "aten::conv2d") conv2d = &s;
    if (s.name == "aten::mm") mm = &s;
  }
  ASSERT_NE(conv2d, nullptr);
  ASSERT_NE(mm, nullptr);
  EXPECT_EQ(conv2d->calls, 3);
  EXPECT_EQ(conv2d->shapes, "[1,4,16,16] [8,4,3,3]");
  EXPECT_EQ(mm->calls, 1);
  EXPECT_EQ(mm->shapes, "[64,64] [64,64]");
  // conv2d dispatches to nested ops, so its self time is below its total.
  EXPECT_LT(conv2d->self_ms, conv2d->total_ms);
  EXPECT_NEAR(self_sum, prof.recorded_ms(), 1e-9);
  for (size_t i = 1; i < stats.size(); ++i) EXPECT_GE(stats[i - 1].self_ms, stats[i].self_ms);
  std::ostringstream os;
  print_op_table(os, stats, 2, prof.recorded_ms());
  EXPECT_NE(os.str().find("self ms"), std::string::npos);
}

TEST(OpProfile, OneAtATime) {
  OpProfile a;
  EXPECT_THROW(OpProfile b, c10::Error);
  a.stop();
  OpProfile c;  // a stopped: a new one may record
}

TEST(OpProfile, MergeSumsEqualKeysAndKeepsTheRest) {
  std::vector<OpStat> into = {{"aten::mm", "[2,3] [3,4]", 2, 5.0, 6.0},
                              {"aten::add", "[2]", 1, 1.0, 1.0}};
  merge_op_stats(
      into, {{"aten::mm", "[2,3] [3,4]", 1, 4.0, 4.5}, {"aten::mm", "[5,3] [3,4]", 3, 7.0, 7.0}});
  ASSERT_EQ(into.size(), 3u);
  // Largest self time first: the merged [2,3] product (9 ms), then [5,3] (7).
  EXPECT_EQ(into[0].shapes, "[2,3] [3,4]");
  EXPECT_EQ(into[0].calls, 3);
  EXPECT_DOUBLE_EQ(into[0].self_ms, 9.0);
  EXPECT_DOUBLE_EQ(into[0].total_ms, 10.5);
  EXPECT_EQ(into[1].shapes, "[5,3] [3,4]");
  EXPECT_EQ(into[2].name, "aten::add");
  EXPECT_EQ(into[2].calls, 1);
}

TEST(CpuFeatures, FlagsOfTheFirstProcessorAsWholeWords) {
  const std::string text =
      "processor\t: 0\nflags\t\t: fpu avx512f avx512_bf16 sse\n\n"
      "processor\t: 1\nflags\t\t: fpu amx_tile\n";
  EXPECT_TRUE(cpuinfo_has_flag(text, "avx512_bf16"));
  EXPECT_TRUE(cpuinfo_has_flag(text, "fpu"));
  EXPECT_FALSE(cpuinfo_has_flag(text, "avx512"));    // a prefix is not the flag
  EXPECT_FALSE(cpuinfo_has_flag(text, "amx_tile"));  // second processor only
  EXPECT_FALSE(cpuinfo_has_flag("", "fpu"));
}

}  // namespace
}  // namespace dtcl
