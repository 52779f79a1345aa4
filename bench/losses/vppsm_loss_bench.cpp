// VPPSM's discriminative loss, forward + backward, at dtcl_tiny_synth's size
// (batch 2, 30 instance maps on the 50 x 25 BEV, 18 GT instances) and at
// DTCLMapper-b's (batch 1, 50 maps on 200 x 100, 30 instances).
#include <benchmark/benchmark.h>

#include <vector>

#include "losses/vppsm_loss.h"

namespace {

// Args: batch, maps (D), BEV rows, BEV columns, GT instances per sample.
void BM_DiscriminativeLoss(benchmark::State& state) {
  const int64_t B = state.range(0), D = state.range(1), H = state.range(2), W = state.range(3),
                M = state.range(4);
  at::manual_seed(0);
  const auto emb = at::randn({B, D, H, W}).set_requires_grad(true);
  std::vector<at::Tensor> masks;
  for (int64_t b = 0; b < B; ++b) {
    // Every cell belongs to one of the M + 1 mask rows, drawn at random (the
    // real masks leave row 0 empty; here all M + 1 rows hold cells).
    const auto owner = at::randint(0, M + 1, {H, W}, at::kLong);
    masks.push_back(owner.unsqueeze(0) == at::arange(M + 1, at::kLong).view({M + 1, 1, 1}));
  }
  for (auto _ : state) {
    const auto t = dtcl::losses::discriminative_loss(emb, masks, 0.5, 3.0);
    (t.var + t.dist).backward();
    emb.mutable_grad().reset();
  }
}
BENCHMARK(BM_DiscriminativeLoss)
    ->Args({2, 30, 50, 25, 18})
    ->Args({1, 50, 200, 100, 30})
    ->Unit(benchmark::kMillisecond);

}  // namespace
