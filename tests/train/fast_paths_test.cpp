// The training fast paths change no loss: a few optimiser steps of
// configs/dtcl_tiny_synth.yaml on a small synthetic world with the
// memory-efficient attention, the frozen-BN fold and the Winograd 3×3
// convolutions (on an AVX-512 CPU) on, then off, give the
// same losses to float rounding — in MapTR's frozen-backbone setting
// (norm_eval, frozen stem + layer1), with the decoder's attention dropout, and
// with the joint self-attention over one-to-one + one-to-many queries; with
// VPPSM on, whose assignments make the losses jump at near-ties, the
// decoder's outputs agree. The steps are SGD so that each loss also pins the
// previous gradients.
// Also train.precision bf16 against fp32.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/cpu_features.h"
#include "core/error.h"
#include "models/history_unroll.h"
#include "synth/synth_dataset.h"
#include "synth_test_options.h"
#include "test_paths.h"
#include "train/map_task.h"

namespace dtcl::train {
namespace {

const std::string& world_root() { return test::synth_world("fast_paths_ds", 2, 3, 0); }

constexpr int kSteps = 3;

/// The test world's config with `sets` and every fast path on or off.
ExperimentConfig config_with(std::vector<std::string> sets, bool fast) {
  sets.push_back(std::string("model.decoder.memory_efficient_attention=") +
                 (fast ? "true" : "false"));
  sets.push_back(std::string("model.backbone.fold_frozen_batchnorm=") + (fast ? "true" : "false"));
  sets.push_back(std::string("train.conv_algorithm=") + (fast ? "winograd" : "direct"));
  sets.push_back("data.batch_size=1");
  return load_experiment(world_root() + "/config.yaml", sets).config;
}

/// The total loss of kSteps SGD steps on samples 0, 1, 2 (each with its
/// history frame), the model and dropout seeded alike for every call.
std::vector<double> step_losses(const std::vector<std::string>& sets, bool fast) {
  const ExperimentConfig cfg = config_with(sets, fast);
  torch::manual_seed(11);
  MapTask task(cfg, torch::kCPU);
  task.model().train();
  torch::optim::SGD opt(task.model().parameters(), torch::optim::SGDOptions(0.05));
  std::vector<double> losses;
  for (int step = 0; step < kSteps; ++step) {
    LossTerms t = forward_single(task, {{step}, 0});
    losses.push_back(t.total.item<double>());
    opt.zero_grad();
    t.total.backward();
    opt.step();
  }
  return losses;
}

void expect_same_losses(const std::vector<std::string>& sets) {
  const std::vector<double> fast = step_losses(sets, true);
  const std::vector<double> plain = step_losses(sets, false);
  ASSERT_EQ(fast.size(), plain.size());
  for (size_t i = 0; i < fast.size(); ++i) {
    ASSERT_TRUE(std::isfinite(plain[i])) << "step " << i;
    // Step 0 compares one forward; each SGD step after it (lr 0.05) carries
    // the previous steps' rounding differences on in the weights.
    const double tol = i == 0 ? 1e-5 : 3e-5;
    EXPECT_NEAR(fast[i], plain[i], tol * std::abs(plain[i])) << "step " << i;
  }
  // The steps train: the losses are not all one value.
  EXPECT_NE(plain.front(), plain.back());
}

// MapTR's setting: frozen BN (norm_eval), frozen stem + layer1, learned
// queries. With VPPSM on, its top-k point pre-selection is discontinuous: a
// BEV changed by float rounding can flip a near-tie and pick other points,
// so the comparison of the backbone fold runs without it (with it the step-0
// loss still agrees to 3e-6 and the step-0 gradients differ by ~1e-3 where a
// tie flipped).
const std::vector<std::string> kMapTRBackbone{
    "model.backbone.norm_eval=true", "model.backbone.frozen_stages=1", "model.vppsm.enabled=false",
    "loss.vppsm.enabled=false"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(FastPaths, FrozenBackboneLossesMatchThePlainPaths) { expect_same_losses(kMapTRBackbone); }

TEST(FastPaths, AttentionDropoutDrawsTheSameMasks) {
  expect_same_losses(with(kMapTRBackbone, {"model.decoder.dropout=0.1"}));
}

const std::vector<std::string> kJointHybrid{
    "model.decoder.decoupled_self_attention=false", "model.hybrid.num_queries=20",
    "loss.one2many.enabled=true", "loss.one2many.repeats=2"};

// The joint self-attention over one-to-one + one-to-many queries, whose
// two-group mask the fast kernel splits into its two diagonal blocks.
TEST(FastPaths, JointHybridAttentionLossesMatchThePlainFormula) {
  expect_same_losses(with(kJointHybrid, {"model.vppsm.enabled=false", "loss.vppsm.enabled=false"}));
}

/// The decoder's outputs (every layer's class logits and points, one-to-one
/// and one-to-many) of one training forward of sample 0 with its history.
at::Tensor first_forward_outputs(const std::vector<std::string>& sets, bool fast) {
  const ExperimentConfig cfg = config_with(sets, fast);
  torch::manual_seed(11);
  MapTask task(cfg, torch::kCPU);
  task.model().train();
  task.load({{0}, 0});
  const models::MapPredictions p = models::forward_with_history(
      task.mapper(), task.batch(), nullptr, training_forward_options(cfg));
  return torch::cat({p.cls_logits.flatten(), p.points.flatten(), p.o2m_cls_logits.flatten(),
                     p.o2m_points.flatten()});
}

// With VPPSM on, the losses are no fit for a comparison: rounding-level
// changes (the split attention's row sums, Winograd's ~1e-6 per layer)
// flip near-ties of the one-to-one assignment or of a GT polyline's best
// ordering (loss_dir 0.0334 against 0.0312 at step 0 on this world). The
// decoder's outputs are continuous: they agree to float rounding.
TEST(FastPaths, JointHybridWithVppsmDecoderOutputsMatchThePlainPaths) {
  const at::Tensor fast = first_forward_outputs(kJointHybrid, true);
  const at::Tensor plain = first_forward_outputs(kJointHybrid, false);
  ASSERT_EQ(fast.sizes(), plain.sizes());
  ASSERT_TRUE(plain.isfinite().all().item<bool>());
  const double scale = plain.abs().max().item<double>();
  EXPECT_LT((fast - plain).abs().max().item<double>(), 1e-4 * scale);
  EXPECT_LT(((fast - plain).norm() / plain.norm()).item<double>(), 1e-5);
}

// train.precision bf16: the backbone and neck in bfloat16 (CPU autocast,
// the folded convolutions cast alike), fp32 master weights. The losses move
// by bfloat16's rounding (8 bits of mantissa) — close to fp32's, not equal.
TEST(Bf16Training, LossesCloseToFp32AndNotEqual) {
  if (!cpu_has_flag("avx512_bf16")) GTEST_SKIP() << "this CPU has no AVX-512 BF16";
  const std::vector<double> fp32 = step_losses(kMapTRBackbone, true);
  const std::vector<double> bf16 =
      step_losses(with(kMapTRBackbone, {"train.precision=bf16"}), true);
  ASSERT_EQ(fp32.size(), bf16.size());
  bool any_differs = false;
  for (size_t i = 0; i < fp32.size(); ++i) {
    ASSERT_TRUE(std::isfinite(bf16[i])) << "step " << i;
    EXPECT_NEAR(bf16[i], fp32[i], 2e-2 * std::abs(fp32[i])) << "step " << i;
    any_differs = any_differs || bf16[i] != fp32[i];
  }
  EXPECT_TRUE(any_differs) << "bf16 gave fp32's losses to the bit: the autocast did not run";
}

TEST(Bf16Training, AmpAndBf16TogetherAreRefusedByName) {
  try {
    load_experiment(world_root() + "/config.yaml", {"train.amp=true", "train.precision=bf16"});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("train.precision"), std::string::npos) << msg;
    EXPECT_NE(msg.find("set one of them"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace dtcl::train
