#include "losses/seg_loss.h"

namespace dtcl::losses {

at::Tensor seg_targets(const at::Tensor& class_mask, int64_t num_logits, int64_t class_dim) {
  TORCH_CHECK(class_mask.defined() && class_dim >= 0 && class_dim < class_mask.dim(),
              "seg_targets: expected a mask with a class dimension ", class_dim);
  const int64_t classes = class_mask.size(class_dim);
  TORCH_CHECK(num_logits == 1 || num_logits == classes, "seg_targets: expected 1 or ", classes,
              " logit channels (the mask's classes), got ", num_logits);
  const auto m = class_mask.to(at::kFloat);
  return num_logits == 1 ? std::get<0>(m.max(class_dim, /*keepdim=*/true)) : m;
}

LossSum seg_bce_loss(const at::Tensor& logits, const at::Tensor& targets, double pos_weight) {
  TORCH_CHECK(logits.defined() && targets.defined() && logits.sizes() == targets.sizes(),
              "seg_bce_loss: expected logits and targets of equal shape, got ",
              logits.defined() ? logits.sizes() : c10::IntArrayRef{}, " and ",
              targets.defined() ? targets.sizes() : c10::IntArrayRef{});
  const auto t = targets.to(logits.device(), logits.scalar_type());
  const auto pw = at::full({}, pos_weight, logits.options());
  // ATen's kernel of nn.BCEWithLogitsLoss (the same numerically stable form).
  const auto sum = at::binary_cross_entropy_with_logits(logits, t, {}, pw, at::Reduction::Sum);
  return {sum, static_cast<double>(logits.numel())};
}

}  // namespace dtcl::losses
