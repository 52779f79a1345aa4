#include "losses/detection_loss.h"

#include <algorithm>

namespace dtcl::losses {

at::Tensor sigmoid_focal_sum(const at::Tensor& logits, const at::Tensor& targets, double alpha,
                             double gamma) {
  // Same form as torchvision's sigmoid_focal_loss: BCE-with-logits is the
  // numerically stable -log(p_t).
  const auto p = logits.sigmoid();
  const auto ce =
      at::binary_cross_entropy_with_logits(logits, targets, {}, {}, at::Reduction::None);
  const auto p_t = p * targets + (1 - p) * (1 - targets);
  const auto a_t = targets * alpha + (1 - targets) * (1 - alpha);
  return (a_t * (1 - p_t).pow(gamma) * ce).sum();
}

DetectionTerms detection_loss(const at::Tensor& cls_logits, const at::Tensor& points,
                              const std::vector<Match>& matches,
                              const std::vector<NormalizedTargets>& targets, double num_pos,
                              const DetectionLossOptions& opt) {
  TORCH_CHECK(cls_logits.dim() == 3 && points.dim() == 4 && cls_logits.size(0) == points.size(0) &&
                  cls_logits.size(1) == points.size(1),
              "detection_loss: expected cls_logits [B, Q, C] and points [B, Q, P, 2], got ",
              cls_logits.sizes(), " and ", points.sizes());
  const int64_t b_size = cls_logits.size(0);
  TORCH_CHECK(static_cast<int64_t>(matches.size()) == b_size &&
                  static_cast<int64_t>(targets.size()) == b_size,
              "detection_loss: expected ", b_size, " matches and targets, got ", matches.size(),
              " and ", targets.size());
  const double norm = std::max(1.0, num_pos);
  const auto dev = cls_logits.device();

  auto cls_targets = at::zeros_like(cls_logits);
  std::vector<at::Tensor> pred_pts, tgt_pts;
  for (int64_t b = 0; b < b_size; ++b) {
    const Match& m = matches[static_cast<size_t>(b)];
    if (m.size() == 0) continue;
    const auto& t = targets[static_cast<size_t>(b)];
    const auto qi = m.pred_idx.to(dev);
    const auto labels = t.labels.to(dev).index_select(0, m.gt_idx.to(dev));
    cls_targets[b].index_put_({qi, labels}, at::ones({m.size()}, cls_targets.options()));
    pred_pts.push_back(points[b].index_select(0, qi));
    // GT drawn in the ordering the matcher chose for each pair.
    const auto gt_pts = t.points.to(dev);
    tgt_pts.push_back(gt_pts.index({m.gt_idx.to(dev), m.ordering.to(dev)}));
  }
  DetectionTerms out;
  out.cls =
      sigmoid_focal_sum(cls_logits, cls_targets, opt.alpha, opt.gamma) * (opt.cls_weight / norm);
  if (pred_pts.empty()) {
    // No positives: keep the graph attached so every parameter gets a (zero) gradient.
    out.pts = points.sum() * 0.0;
    out.dir = points.sum() * 0.0;
    return out;
  }
  const auto pred = at::cat(pred_pts);  // [M, P, 2] normalised
  const auto tgt = at::cat(tgt_pts).to(pred.scalar_type());
  out.pts = (pred - tgt).abs().sum() * (opt.pts_weight / norm);
  if (!opt.with_dir) {
    out.dir = points.sum() * 0.0;
    return out;
  }
  const auto pred_m = denormalize_points(pred, opt.range);
  const auto tgt_m = denormalize_points(tgt, opt.range);
  const auto e_pred = pred_m.slice(1, 1) - pred_m.slice(1, 0, -1);
  const auto e_tgt = tgt_m.slice(1, 1) - tgt_m.slice(1, 0, -1);
  const auto cos = at::cosine_similarity(e_pred, e_tgt, -1, 1e-8);
  out.dir = (1 - cos).sum() * (opt.dir_weight / norm);
  return out;
}

}  // namespace dtcl::losses
