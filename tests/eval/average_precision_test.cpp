// The AP table shared by the Chamfer AP and the C-mAP: ranked AP against
// hand-derived values, and the report rows character for character.
#include <gtest/gtest.h>

#include <vector>

#include "eval/average_precision.h"
#include "eval/chamfer_ap.h"
#include "eval/consistency/cmap.h"

namespace dtcl::eval {
namespace {

// TP, FP, TP against 2 GTs: recalls 0.5, 0.5, 1; precisions 1, 0.5, 2/3.
// Area AP: 0.5·1 (recall 0 → 0.5 at the best precision to the right, 1) +
// 0.5·(2/3) = 5/6.
TEST(RankedAveragePrecision, IsTheAreaUnderTheRankedCurve) {
  const std::vector<bool> tp{true, false, true};
  auto is_tp = [&](size_t k) { return static_cast<bool>(tp[k]); };
  EXPECT_NEAR(ranked_average_precision<double>(3, 2, is_tp), 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(ranked_average_precision<float>(3, 2, is_tp), 5.0f / 6.0f, 1e-6f);
  // All FPs: precision 0 everywhere.
  EXPECT_EQ(ranked_average_precision<float>(2, 2, [](size_t) { return false; }), 0.0f);
  // Nothing predicted: recall 0 → AP 0.
  EXPECT_EQ(ranked_average_precision<double>(0, 4, is_tp), 0.0);
}

ApTable two_classes() {
  ApTable t;
  t.reset({"divider", "ped_crossing"}, {0.5, 1.0});
  t.ap = {{0.25, 0.5}, {1.0, 0.0}};
  t.ap_mean = {0.375, 0.5};
  t.num_gts = {3, 4};
  t.num_preds = {5, 16};
  return t;
}

TEST(ApTable, ResetNamesTheTableAndZeroesIt) {
  ApTable t = two_classes();
  t.reset({"a", "b", "c"}, {1.5});
  EXPECT_EQ(t.class_names.size(), 3u);
  EXPECT_EQ(t.ap, (std::vector<std::vector<double>>(3, std::vector<double>{0.0})));
  EXPECT_EQ(t.ap_mean, std::vector<double>(3, 0.0));
  EXPECT_EQ(t.num_gts, std::vector<int64_t>(3, 0));
  EXPECT_EQ(t.num_preds, std::vector<int64_t>(3, 0));
}

TEST(FormatTable, PrintsTheChamferReport) {
  EvalResult r;
  static_cast<ApTable&>(r) = two_classes();
  r.map = 0.4375;
  r.num_samples = 2;
  r.num_threads = 1;
  r.seconds = 0.5;
  EXPECT_EQ(format_table(r),
            "class           AP@0.5    AP@1.0        AP        GT      pred\n"
            "divider         0.2500    0.5000    0.3750         3         5\n"
            "ped_crossing    1.0000    0.0000    0.5000         4        16\n"
            "mAP 0.4375  (2 samples, 1 threads, 0.50 s)\n");
}

TEST(FormatTable, PrintsTheCmapReport) {
  CmapResult r;
  static_cast<ApTable&>(r) = two_classes();
  r.num_pred_tracks = {2, 7};
  r.cmap = 0.4375;
  r.num_samples = 2;
  r.num_scenes = 1;
  r.num_threads = 2;
  r.seconds = 1.25;
  EXPECT_EQ(format_cmap_table(r),
            "class          CAP@0.5   CAP@1.0      C-AP        GT      pred    tracks\n"
            "divider         0.2500    0.5000    0.3750         3         5         2\n"
            "ped_crossing    1.0000    0.0000    0.5000         4        16         7\n"
            "C-mAP 0.4375  (2 samples, 1 scenes, tracks built (score > thr), 2 threads, "
            "1.25 s)\n");
}

}  // namespace
}  // namespace dtcl::eval
