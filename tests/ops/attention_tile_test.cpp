// The fused tile passes of the attention kernel (ops/detail/attention_tile.h)
// against the ATen ops they replace, bit for bit: row lengths with and
// without an 8-float tail, bool and float masks, a mask shared by every
// batch row, a row with a NaN, a fully blocked row.
#include <gtest/gtest.h>

#include <ATen/ATen.h>

#include <limits>

#include "ops/detail/attention_tile.h"

namespace dtcl::ops::detail {
namespace {

TileMask view_of(const at::Tensor& t) {
  TileMask m;
  m.data = t.data_ptr();
  m.is_bool = t.scalar_type() == at::kBool;
  m.stride_b = t.size(0) == 1 ? 0 : t.stride(0);
  m.stride_r = t.stride(1);
  return m;
}

/// equal, with NaN == NaN.
bool same(const at::Tensor& a, const at::Tensor& b) {
  return a.sizes() == b.sizes() && at::equal(a.isnan(), b.isnan()) &&
         at::equal(a.nan_to_num(0, 0, 0), b.nan_to_num(0, 0, 0));
}

struct Case {
  int64_t bh, n, kb;
};

class AttentionTile : public testing::TestWithParam<Case> {};

TEST_P(AttentionTile, MaskAndRowMaxEqualMaskedFillAndMax) {
  const Case c = GetParam();
  at::manual_seed(1);
  for (const bool shared : {true, false}) {
    const at::Tensor blocked = at::rand({shared ? 1 : c.bh, c.n, c.kb}) < 0.3;
    blocked[0][0].fill_(true);  // a fully blocked row: max −∞
    if (c.n > 1) blocked.narrow(1, 1, 1).narrow(2, c.kb - 1, 1).fill_(false);  // the NaN's key
    at::Tensor s = at::randn({c.bh, c.n, c.kb}) * 4;
    if (c.n > 1) s[0][1][c.kb - 1] = std::numeric_limits<float>::quiet_NaN();
    const at::Tensor want = s.masked_fill(blocked, -std::numeric_limits<float>::infinity());
    const at::Tensor want_max = std::get<0>(want.max(-1, true));
    at::Tensor got = s.clone(), got_max = at::empty({c.bh, c.n, 1});
    mask_and_row_max(got.data_ptr<float>(), c.bh, c.n, c.kb, view_of(blocked),
                     got_max.data_ptr<float>());
    EXPECT_TRUE(same(got, want)) << "shared " << shared;
    EXPECT_TRUE(same(got_max, want_max)) << "shared " << shared;
    if (c.n > 1) {
      EXPECT_TRUE(std::isnan(got_max[0][1][0].item<float>()));
    }
  }
  // Without a mask only the maximum is taken.
  const at::Tensor s = at::randn({c.bh, c.n, c.kb});
  at::Tensor got = s.clone(), got_max = at::empty({c.bh, c.n, 1});
  mask_and_row_max(got.data_ptr<float>(), c.bh, c.n, c.kb, TileMask{}, got_max.data_ptr<float>());
  EXPECT_TRUE(same(got, s));
  EXPECT_TRUE(same(got_max, std::get<0>(s.max(-1, true))));
}

TEST_P(AttentionTile, NormaliseAndDropEqualDivAndMul) {
  const Case c = GetParam();
  at::manual_seed(2);
  const at::Tensor e = at::rand({c.bh, c.n, c.kb});
  const at::Tensor l = e.sum(-1, true) * 1.3;
  for (const at::ScalarType mask_type : {at::kBool, at::kFloat}) {
    const at::Tensor keep = (at::rand({c.bh, c.n, c.kb}) < 0.9).to(mask_type);
    at::Tensor got = e.clone(), probs = at::empty_like(e);
    normalise_and_drop(got.data_ptr<float>(), c.bh, c.n, c.kb, l.data_ptr<float>(), view_of(keep),
                       probs.data_ptr<float>());
    EXPECT_TRUE(same(probs, e / l)) << mask_type;
    EXPECT_TRUE(same(got, e * keep)) << mask_type;
  }
  at::Tensor got = e.clone();
  normalise_and_drop(got.data_ptr<float>(), c.bh, c.n, c.kb, l.data_ptr<float>(), TileMask{},
                     nullptr);
  EXPECT_TRUE(same(got, e));
}

TEST_P(AttentionTile, BackwardPassesEqualTheAtenComposition) {
  const Case c = GetParam();
  at::manual_seed(3);
  const at::Tensor p = at::rand({c.bh, c.n, c.kb}).softmax(-1);
  const at::Tensor dp = at::randn({c.bh, c.n, c.kb});
  const at::Tensor d = at::randn({c.bh, c.n, 1});
  const double scale = 1.0 / (1.0 - 0.1);
  const auto fscale = static_cast<float>(scale);
  for (const at::ScalarType mask_type : {at::kBool, at::kFloat}) {
    const at::Tensor keep = (at::rand({c.bh, c.n, c.kb}) < 0.9).to(mask_type);
    at::Tensor pd = at::empty_like(p);
    dropped_probs(p.data_ptr<float>(), view_of(keep), fscale, c.bh, c.n, c.kb,
                  pd.data_ptr<float>());
    EXPECT_TRUE(same(pd, p * keep * scale)) << mask_type;
    at::Tensor got = dp.clone();
    softmax_grad_tile(got.data_ptr<float>(), p.data_ptr<float>(), d.data_ptr<float>(),
                      view_of(keep), fscale, c.bh, c.n, c.kb);
    EXPECT_TRUE(same(got, dp.clone().mul_(keep).mul_(scale).sub_(d).mul_(p))) << mask_type;
  }
  at::Tensor got = dp.clone();
  softmax_grad_tile(got.data_ptr<float>(), p.data_ptr<float>(), d.data_ptr<float>(), TileMask{},
                    fscale, c.bh, c.n, c.kb);
  EXPECT_TRUE(same(got, dp.clone().sub_(d).mul_(p)));
}

INSTANTIATE_TEST_SUITE_P(Tiles, AttentionTile,
                         testing::Values(Case{3, 5, 8}, Case{4, 7, 35}, Case{2, 130, 350},
                                         Case{1, 1, 3}),
                         [](const testing::TestParamInfo<Case>& i) {
                           return "bh" + std::to_string(i.param.bh) + "_n" +
                                  std::to_string(i.param.n) + "_kb" + std::to_string(i.param.kb);
                         });

}  // namespace
}  // namespace dtcl::ops::detail
