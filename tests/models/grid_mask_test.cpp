// GridMask (MapTR's use_grid_mask): the mask of a known draw derived by
// hand, the draw's ranges, one mask for every camera, and the model applying
// it in training only.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "models/grid_mask.h"

namespace dtcl::models {
namespace {

TEST(GridMask, MaskOfAKnownDrawByHand) {
  // h = w = 6: canvas 9 x 9, period d = 3, l = min(max(int(3 * 0.5 + 0.5), 1), 2) = 2.
  // Rows: stripes [st_h + 3i, +2) for i < 3 with st_h = 0 -> canvas rows 0,1 3,4 6,7 are
  // stripes; cropped from row (9 - 6) / 2 = 1: image rows 0..5 = canvas 1..6 ->
  // stripe flags 1 0 1 1 0 1. Columns with st_w = 1: canvas 1,2 4,5 7,8 -> image
  // columns = canvas 1..6 -> 1 1 0 1 1 0. Mode 1 keeps a cell on a row or a
  // column stripe.
  GridMaskOptions o;
  GridMaskDraw d;
  d.apply = true;
  d.d = 3;
  d.st_h = 0;
  d.st_w = 1;
  const auto m = grid_mask(6, 6, d, o);
  const float r[6] = {1, 0, 1, 1, 0, 1}, c[6] = {1, 1, 0, 1, 1, 0};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      EXPECT_EQ(m[i][j].item<float>(), (r[i] > 0 || c[j] > 0) ? 1.0f : 0.0f) << i << "," << j;
  // Mode 0 is the complement.
  o.mode = 0;
  EXPECT_TRUE(grid_mask(6, 6, d, o).equal(1 - m));
  // Only rows.
  o.mode = 1;
  o.use_w = false;
  const auto rows_only = grid_mask(6, 6, d, o);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(rows_only[i][4].item<float>(), r[i]);
}

TEST(GridMask, DrawRangesAndProbability) {
  GridMaskOptions o;
  std::mt19937_64 rng(7);
  int applied = 0;
  for (int k = 0; k < 2000; ++k) {
    const auto d = draw_grid_mask(rng, 10, o);
    if (!d.apply) continue;
    ++applied;
    EXPECT_GE(d.d, 2);
    EXPECT_LE(d.d, 9);  // randint(2, h): [2, h)
    EXPECT_GE(d.st_h, 0);
    EXPECT_LT(d.st_h, d.d);
    EXPECT_LT(d.st_w, d.d);
  }
  EXPECT_NEAR(applied / 2000.0, 0.7, 0.04);
  o.prob = 0.0;
  EXPECT_FALSE(draw_grid_mask(rng, 10, o).apply);
  // The same seed, the same draw.
  std::mt19937_64 a(11), b(11);
  o.prob = 1.0;
  const auto da = draw_grid_mask(a, 480, o), db = draw_grid_mask(b, 480, o);
  EXPECT_EQ(da.d, db.d);
  EXPECT_EQ(da.st_h, db.st_h);
  EXPECT_EQ(da.st_w, db.st_w);
}

TEST(GridMask, OneMaskForEveryCamera) {
  GridMaskOptions o;
  o.prob = 1.0;
  std::mt19937_64 rng(3);
  const auto x = torch::ones({4, 3, 20, 30});
  const auto y = apply_grid_mask(x, rng, o);
  EXPECT_TRUE(y[0].equal(y[3]));
  EXPECT_TRUE(y[1][0].equal(y[1][2]));
  EXPECT_GT(y.sum().item<double>(), 0.0);
  EXPECT_LT(y.sum().item<double>(), x.sum().item<double>());
}

}  // namespace
}  // namespace dtcl::models
