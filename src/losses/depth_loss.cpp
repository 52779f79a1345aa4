#include "losses/depth_loss.h"

#include <cmath>

namespace dtcl::losses {

at::Tensor depth_targets(const at::Tensor& depth_m, int64_t h, int64_t w, double dmin, double step,
                         int64_t num_bins) {
  TORCH_CHECK(depth_m.dim() == 4, "depth_targets: expected depth [B, N, H, W], got ",
              depth_m.sizes());
  const int64_t b = depth_m.size(0), n = depth_m.size(1), hh = depth_m.size(2),
                ww = depth_m.size(3);
  TORCH_CHECK(h > 0 && w > 0 && hh % h == 0 && ww % w == 0, "depth_targets: expected H, W (", hh,
              ", ", ww, ") to be multiples of the feature grid (", h, ", ", w, ")");
  const int64_t fh = hh / h, fw = ww / w;
  auto d = depth_m.to(at::kFloat).reshape({b, n, h, fh, w, fw}).permute({0, 1, 2, 4, 3, 5});
  d = d.reshape({b, n, h, w, fh * fw});
  // Minimum over the patch of the non-zero depths (empty patches stay 0).
  const auto big = at::full_like(d, 1e9f);
  auto dmin_patch = std::get<0>(at::where(d > 0, d, big).min(-1));
  dmin_patch = at::where(dmin_patch >= 1e9f, at::zeros_like(dmin_patch), dmin_patch);
  const auto bin = ((dmin_patch - dmin) / step).floor();
  const auto valid = (dmin_patch > 0) & (bin >= 0) & (bin < static_cast<double>(num_bins));
  const auto idx = at::where(valid, bin, at::zeros_like(bin)).to(at::kLong);
  auto onehot = at::one_hot(idx, num_bins).to(at::kFloat) * valid.unsqueeze(-1).to(at::kFloat);
  return onehot.permute({0, 1, 4, 2, 3}).contiguous();  // [B, N, D, h, w]
}

LossSum depth_loss(const at::Tensor& probs, const at::Tensor& targets, DepthLossForm form) {
  TORCH_CHECK(probs.dim() == 5 && probs.sizes() == targets.sizes(),
              "depth_loss: expected probs and targets [B, N, D, h, w] of equal shape, got ",
              probs.sizes(), " and ", targets.sizes());
  const auto t = targets.to(probs.device(), probs.scalar_type());
  // all_bins: every bin of a cell with a target; true_bin: the target
  // elements themselves (MapTRv2's element-wise depth_labels > 0).
  const auto mask =
      form == DepthLossForm::kTrueBin ? t > 0 : (t.sum(2, /*keepdim=*/true) > 0).expand_as(probs);
  const auto cells = (t.sum(2) > 0).sum().item<double>();
  const auto p = probs.masked_select(mask);
  const auto tt = t.masked_select(mask);
  const auto bce = at::binary_cross_entropy(p, tt, {}, at::Reduction::Sum);
  return {bce, form == DepthLossForm::kTrueBin ? mask.sum().item<double>() : cells};
}

}  // namespace dtcl::losses
