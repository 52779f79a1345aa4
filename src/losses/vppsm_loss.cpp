#include "losses/vppsm_loss.h"

#include <algorithm>
#include <vector>

namespace dtcl::losses {
namespace {

// ‖x‖ along `dim` with a tiny floor inside the root: the gradient of a plain
// norm is undefined at 0, which happens when an instance has one pixel.
at::Tensor safe_norm(const at::Tensor& x, int64_t dim) {
  return (x.pow(2).sum(dim) + 1e-12).sqrt();
}

}  // namespace

DiscriminativeTerms discriminative_loss(const at::Tensor& embeddings,
                                        const std::vector<at::Tensor>& masks, double delta_v,
                                        double delta_d) {
  TORCH_CHECK(embeddings.dim() == 4, "discriminative_loss: expected embeddings [B, D, H, W], got ",
              embeddings.sizes());
  const int64_t b_size = embeddings.size(0);
  TORCH_CHECK(static_cast<int64_t>(masks.size()) == b_size, "discriminative_loss: expected ",
              b_size, " instance masks, got ", masks.size());
  auto var = embeddings.sum() * 0.0;
  auto dist = embeddings.sum() * 0.0;
  for (int64_t b = 0; b < b_size; ++b) {
    const auto& mk = masks[static_cast<size_t>(b)];
    if (!mk.defined() || mk.numel() == 0) continue;
    TORCH_CHECK(
        mk.dim() == 3 && mk.size(1) == embeddings.size(2) && mk.size(2) == embeddings.size(3),
        "discriminative_loss: expected masks [M + 1, ", embeddings.size(2), ", ",
        embeddings.size(3), "], got ", mk.sizes());
    const auto e = embeddings[b].flatten(1);                             // [D, HW]
    const auto m = mk.to(embeddings.device()).to(at::kBool).flatten(1);  // [M + 1, HW]
    const at::Tensor counts = m.sum(1).cpu();
    const auto count = counts.accessor<int64_t, 1>();
    // Every instance's pixels in one gather, then split: one gradient
    // scatter into [D, HW] in backward instead of a dense one per instance.
    // Each piece holds what e.index({":", m[k]}) picks (ascending pixels).
    // The pieces run from the last instance to the first, so the scatter
    // adds a pixel's contributions in the order autograd summed the
    // per-instance gradients (the last instance's first): the same sums,
    // bit for bit.
    const at::Tensor pixel_ids = at::nonzero(m.flip(0)).select(1, 1);
    std::vector<int64_t> sizes;  // last instance first
    for (int64_t k = m.size(0) - 1; k >= 0; --k) {
      if (count[k] > 0) sizes.push_back(count[k]);
    }
    if (sizes.empty()) continue;
    const std::vector<at::Tensor> pieces =
        e.index_select(1, pixel_ids).split_with_sizes(sizes, /*dim=*/1);
    std::vector<at::Tensor> centres;
    at::Tensor var_b = embeddings.sum() * 0.0;
    for (auto it = pieces.rbegin(); it != pieces.rend(); ++it) {  // first instance first
      const auto pix = it->contiguous();                          // [D, n_k]
      const auto mu = pix.mean(1, /*keepdim=*/true);
      const auto d = safe_norm(pix - mu, 0);
      var_b = var_b + (d - delta_v).clamp_min(0).pow(2).mean();
      centres.push_back(mu.squeeze(1));
    }
    const auto kk = static_cast<int64_t>(centres.size());
    if (kk == 0) continue;
    var = var + var_b / static_cast<double>(kk);
    if (kk < 2) continue;
    const auto mu = at::stack(centres);                                // [K, D]
    const auto pd = safe_norm(mu.unsqueeze(0) - mu.unsqueeze(1), -1);  // [K, K]
    const auto off_diag = 1 - at::eye(kk, pd.options());
    const auto hinge = (delta_d - pd).clamp_min(0).pow(2) * off_diag;
    dist = dist + hinge.sum() / static_cast<double>(kk * (kk - 1));
  }
  return {var / static_cast<double>(std::max<int64_t>(b_size, 1)),
          dist / static_cast<double>(std::max<int64_t>(b_size, 1))};
}

at::Tensor semantic_ce_loss(const at::Tensor& logits, const at::Tensor& labels,
                            const std::vector<double>& class_weights) {
  TORCH_CHECK(logits.dim() == 4 && labels.dim() == 3 && logits.size(0) == labels.size(0) &&
                  logits.size(2) == labels.size(1) && logits.size(3) == labels.size(2),
              "semantic_ce_loss: expected logits [B, C + 1, H, W] and labels [B, H, W], got ",
              logits.sizes(), " and ", labels.sizes());
  TORCH_CHECK(static_cast<int64_t>(class_weights.size()) == logits.size(1),
              "semantic_ce_loss: expected ", logits.size(1), " class weights, got ",
              class_weights.size());
  const auto w =
      at::tensor(class_weights, logits.options().dtype(at::kDouble)).to(logits.scalar_type());
  const auto lab = labels.to(logits.device()).to(at::kLong);
  // reduction none + mean over kept pixels = the release's "plain mean"
  // (PyTorch's weighted mean would divide by the summed weights instead).
  const auto per_pixel = at::cross_entropy_loss(logits, lab, w, at::Reduction::None, 255);
  const auto kept = (lab != 255).sum().clamp_min(1).to(logits.scalar_type());
  return per_pixel.sum() / kept;
}

}  // namespace dtcl::losses
