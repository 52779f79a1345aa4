// chunked_attention: the tiled online-softmax kernel vs the plain formula
// (values and gradients, at block sizes that cut rows and keys in uneven
// pieces), finite-difference gradients of both, attention dropout with the
// same draws as at::dropout, the masks, and the error messages.
#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include "grad_check.h"
#include "ops/chunked_attention.h"
#include "test_paths.h"

namespace dtcl::ops {
namespace {

using test::grad_check;
using test::max_abs_diff;

constexpr double kFloatTol = 1e-5;

enum class MaskKind { kNone, kShared, kPerRow, kHybrid };

struct AttnCase {
  const char* name;
  int64_t bh, sq, sk, d, dv;
  MaskKind mask;
  AttentionBlocks blocks;
};

void PrintTo(const AttnCase& c, std::ostream* os) {
  *os << c.name << "{BH=" << c.bh << " Sq=" << c.sq << " Sk=" << c.sk << " D=" << c.d
      << " Dv=" << c.dv << " blocks=" << c.blocks.queries << "x" << c.blocks.keys << "}";
}

/// The decoder's hybrid mask for 4 instances of `rep` tokens, 2 of them
/// one-to-one: token t belongs to instance t / rep; the two groups do not see
/// each other (models::hybrid_attention_mask).
at::Tensor hybrid_mask(int64_t tokens, int64_t rep) {
  const at::Tensor group = at::arange(tokens, at::kLong).div(rep, "floor") >= 2;
  return group.unsqueeze(1) != group.unsqueeze(0);
}

/// A mask that blocks about a third of the entries but never a whole row.
at::Tensor random_mask(std::vector<int64_t> shape) {
  at::Tensor m = at::rand(shape) < 0.35;
  m.select(-1, 0).fill_(false);
  return m;
}

struct AttnInputs {
  at::Tensor q, k, v, blocked;
};

AttnInputs make_inputs(const AttnCase& c, at::ScalarType dtype) {
  const auto opt = at::TensorOptions().dtype(dtype);
  AttnInputs in;
  // Scores of a few units, so the softmax is far from uniform.
  in.q = at::randn({c.bh, c.sq, c.d}, opt) * 1.5;
  in.k = at::randn({c.bh, c.sk, c.d}, opt);
  in.v = at::randn({c.bh, c.sk, c.dv}, opt);
  switch (c.mask) {
    case MaskKind::kNone: break;
    case MaskKind::kShared: in.blocked = random_mask({c.sq, c.sk}); break;
    case MaskKind::kPerRow: in.blocked = random_mask({c.bh, c.sq, c.sk}); break;
    case MaskKind::kHybrid: in.blocked = hybrid_mask(c.sq, c.sq / 4); break;
  }
  return in;
}

struct AttnRun {
  at::Tensor out, dq, dk, dv;
};

AttnRun run(const AttnInputs& in, KernelImpl impl, AttentionBlocks blocks, double p,
            bool training) {
  const at::Tensor q = in.q.clone().set_requires_grad(true);
  const at::Tensor k = in.k.clone().set_requires_grad(true);
  const at::Tensor v = in.v.clone().set_requires_grad(true);
  AttnRun r;
  r.out = chunked_attention(q, k, v, in.blocked, p, training, impl, blocks);
  const at::Tensor w = at::arange(r.out.numel(), r.out.options()).view(r.out.sizes()).cos();
  (r.out * w).sum().backward();
  r.dq = q.grad();
  r.dk = k.grad();
  r.dv = v.grad();
  return r;
}

void expect_close(const AttnRun& a, const AttnRun& b, double tol) {
  ASSERT_EQ(a.out.sizes(), b.out.sizes());
  EXPECT_LE(max_abs_diff(a.out, b.out), tol);
  ASSERT_TRUE(a.dq.defined() && a.dk.defined() && a.dv.defined());
  ASSERT_TRUE(b.dq.defined() && b.dk.defined() && b.dv.defined());
  EXPECT_LE(max_abs_diff(a.dq, b.dq), tol * 10);
  EXPECT_LE(max_abs_diff(a.dk, b.dk), tol * 10);
  EXPECT_LE(max_abs_diff(a.dv, b.dv), tol * 10);
}

class ChunkedAttentionTest : public ::testing::TestWithParam<AttnCase> {};

TEST_P(ChunkedAttentionTest, FastMatchesReferenceValuesAndGradients) {
  const AttnCase& c = GetParam();
  const AttnInputs in = make_inputs(c, at::kFloat);
  const AttnRun fast = run(in, KernelImpl::kFast, c.blocks, 0.0, true);
  const AttnRun ref = run(in, KernelImpl::kReference, c.blocks, 0.0, true);
  ASSERT_EQ(fast.out.sizes(), at::IntArrayRef({c.bh, c.sq, c.dv}));
  expect_close(fast, ref, kFloatTol);
}

TEST_P(ChunkedAttentionTest, DropoutDrawsWhatAtDropoutDraws) {
  const AttnCase& c = GetParam();
  const AttnInputs in = make_inputs(c, at::kFloat);
  at::manual_seed(7);
  const AttnRun fast = run(in, KernelImpl::kFast, c.blocks, 0.3, true);
  at::manual_seed(7);
  const AttnRun ref = run(in, KernelImpl::kReference, c.blocks, 0.3, true);
  expect_close(fast, ref, kFloatTol);
  // The dropout acts: the output differs from the undropped one.
  if (c.sq * c.sk > 0) {
    const AttnRun plain = run(in, KernelImpl::kFast, c.blocks, 0.0, true);
    EXPECT_GT(max_abs_diff(fast.out, plain.out), 1e-3);
  }
}

TEST_P(ChunkedAttentionTest, FiniteDifferenceGradientsBothImpls) {
  const AttnCase& c = GetParam();
  if (c.bh * c.sq * c.sk == 0) GTEST_SKIP() << "nothing to differentiate";
  const AttnInputs in = make_inputs(c, at::kDouble);
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const auto res = grad_check(
        [&](const std::vector<at::Tensor>& x) {
          return chunked_attention(x[0], x[1], x[2], in.blocked, 0.0, false, impl, c.blocks);
        },
        {in.q, in.k, in.v});
    EXPECT_TRUE(res.ok) << impl << ": " << res.message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, ChunkedAttentionTest,
    ::testing::Values(AttnCase{"one_tile", 2, 5, 6, 3, 2, MaskKind::kNone, {0, 0}},
                      AttnCase{"query_blocks", 2, 7, 6, 3, 2, MaskKind::kNone, {3, 0}},
                      AttnCase{"key_blocks_online_softmax", 2, 7, 9, 3, 4, MaskKind::kNone, {3, 4}},
                      AttnCase{"one_by_one", 1, 4, 5, 2, 2, MaskKind::kNone, {1, 1}},
                      AttnCase{"shared_mask", 3, 8, 7, 3, 2, MaskKind::kShared, {3, 2}},
                      AttnCase{"per_row_mask", 3, 8, 7, 3, 2, MaskKind::kPerRow, {5, 3}},
                      AttnCase{"hybrid_groups", 2, 8, 8, 4, 4, MaskKind::kHybrid, {3, 3}},
                      AttnCase{"no_queries", 2, 0, 5, 3, 2, MaskKind::kNone, {0, 0}},
                      AttnCase{"no_keys", 2, 4, 0, 3, 2, MaskKind::kNone, {0, 0}}),
    [](const ::testing::TestParamInfo<AttnCase>& info) { return std::string(info.param.name); });

// Two groups of unequal size (3 + 7, as 50 one-to-one + 300 one-to-many):
// the fast kernel's diagonal blocks against the masked formula, with
// dropout; one entry unblocked across the groups is no longer a two-group
// mask and runs the masked tiles.
TEST(ChunkedAttention, UnequalTwoGroupMaskAndANearMiss) {
  const AttnCase c{"two_groups", 2, 10, 10, 3, 2, MaskKind::kNone, {0, 0}};
  AttnInputs in = make_inputs(c, at::kFloat);
  const at::Tensor group = at::arange(10, at::kLong) >= 3;
  const at::Tensor two_groups = group.unsqueeze(1) != group.unsqueeze(0);
  at::Tensor near_miss = two_groups.clone();
  near_miss[1][6] = false;
  for (const at::Tensor& mask : {two_groups, near_miss}) {
    in.blocked = mask;
    at::manual_seed(3);
    const AttnRun fast = run(in, KernelImpl::kFast, c.blocks, 0.2, true);
    at::manual_seed(3);
    const AttnRun ref = run(in, KernelImpl::kReference, c.blocks, 0.2, true);
    expect_close(fast, ref, kFloatTol);
  }
}

// A key block whose entries of a row are all blocked (the row's maximum
// comes from a later block) must contribute nothing, not NaN.
TEST(ChunkedAttention, KeyBlockBlockedForARowIsSkipped) {
  const AttnCase c{"masked_first_block", 2, 4, 6, 3, 2, MaskKind::kShared, {2, 2}};
  AttnInputs in = make_inputs(c, at::kFloat);
  in.blocked = at::zeros({4, 6}, at::kBool);
  in.blocked.narrow(1, 0, 2).fill_(true);     // the first key block of every row
  in.blocked[1].narrow(0, 2, 2).fill_(true);  // row 1 sees only the last block
  const AttnRun fast = run(in, KernelImpl::kFast, c.blocks, 0.0, true);
  EXPECT_FALSE(fast.out.isnan().any().item<bool>());
  expect_close(fast, run(in, KernelImpl::kReference, c.blocks, 0.0, true), kFloatTol);
}

// Hand-derived: one query, keys with scores 0 and ln 3 → weights 1/4, 3/4.
TEST(ChunkedAttention, HandDerivedWeights) {
  const at::Tensor q = at::tensor({1.0f}).view({1, 1, 1});
  const at::Tensor k = at::tensor({0.0f, std::log(3.0f)}).view({1, 2, 1});
  const at::Tensor v = at::tensor({4.0f, 8.0f}).view({1, 2, 1});
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    EXPECT_NEAR(chunked_attention(q, k, v, {}, 0.0, false, impl, {1, 1}).item<float>(), 7.0f, 1e-6)
        << impl;
    // Blocking the second key leaves the first one's value.
    at::Tensor blocked = at::zeros({1, 2}, at::kBool);
    blocked[0][1] = true;
    EXPECT_FLOAT_EQ(chunked_attention(q, k, v, blocked, 0.0, false, impl).item<float>(), 4.0f)
        << impl;
  }
}

TEST(ChunkedAttention, EvaluationIgnoresDropout) {
  const AttnCase c{"eval", 2, 6, 6, 3, 2, MaskKind::kNone, {4, 4}};
  const AttnInputs in = make_inputs(c, at::kFloat);
  for (KernelImpl impl : {KernelImpl::kFast, KernelImpl::kReference}) {
    const at::Tensor a = chunked_attention(in.q, in.k, in.v, {}, 0.5, false, impl, c.blocks);
    const at::Tensor b = chunked_attention(in.q, in.k, in.v, {}, 0.0, true, impl, c.blocks);
    EXPECT_TRUE(a.equal(b)) << impl;
  }
}

TEST(ChunkedAttention, RejectsBadMaskAndDropout) {
  const at::Tensor q = at::zeros({2, 3, 4}), k = at::zeros({2, 5, 4}), v = at::zeros({2, 5, 1});
  DTCL_EXPECT_THROW_TYPE_CONTAINS(
      chunked_attention(q, k, v, at::zeros({3, 4}, at::kBool), 0.0, false), c10::Error,
      "chunked_attention: expected blocked [3, 5] or [2, 3, 5], got [3, 4]");
  DTCL_EXPECT_THROW_TYPE_CONTAINS(chunked_attention(q, k, v, at::zeros({3, 5}), 0.0, false),
                                  c10::Error, "chunked_attention: expected a bool mask, got Float");
  DTCL_EXPECT_THROW_TYPE_CONTAINS(chunked_attention(q, k, v, {}, 1.0, true), c10::Error,
                                  "chunked_attention: expected dropout_p in [0, 1), got 1");
  DTCL_EXPECT_THROW_TYPE_CONTAINS(chunked_attention(q, at::zeros({2, 5, 3}), v, {}, 0.0, false),
                                  c10::Error,
                                  "chunked_attention: expected k [2, S_k, 4], got [2, 5, 3]");
}

}  // namespace
}  // namespace dtcl::ops
