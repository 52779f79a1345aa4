#include "losses/map_matcher.h"

#include <limits>

#include "core/assignment/linear_assignment.h"

namespace dtcl::losses {

NormalizedTargets normalize_targets(const at::Tensor& labels, const at::Tensor& points_m,
                                    const Range2d& range) {
  NormalizedTargets t;
  if (!labels.defined() || labels.numel() == 0) {
    t.labels = at::zeros({0}, at::kLong);
    const int64_t s = points_m.defined() && points_m.dim() == 4 ? points_m.size(1) : 1;
    const int64_t p = points_m.defined() && points_m.dim() == 4 ? points_m.size(2) : 1;
    t.points = at::zeros({0, s, p, 2});
    t.valid = at::zeros({0, s}, at::kBool);
    return t;
  }
  TORCH_CHECK(points_m.dim() == 4 && points_m.size(-1) == 2 && points_m.size(0) == labels.size(0),
              "normalize_targets: expected points [G, S, P, 2] with G = ", labels.size(0), ", got ",
              points_m.sizes());
  t.labels = labels.to(at::kLong);
  const auto p = points_m.to(at::kFloat);
  // MapTR pads unused orderings with -10000; anything below -9999 m is padding.
  t.valid = (p > -9999.0f).all(-1).all(-1);
  TORCH_CHECK(t.valid.any(1).all().item<bool>(),
              "normalize_targets: expected every GT instance to have a valid ordering");
  t.points = normalize_points(p, range) * t.valid.unsqueeze(-1).unsqueeze(-1);
  return t;
}

NormalizedTargets repeat_targets(const NormalizedTargets& t, int64_t k) {
  TORCH_CHECK(k >= 1, "repeat_targets: expected k >= 1, got ", k);
  NormalizedTargets r;
  r.labels = t.labels.repeat({k});
  r.points = t.points.repeat({k, 1, 1, 1});
  r.valid = t.valid.repeat({k, 1});
  return r;
}

MatchCost match_cost(const at::Tensor& cls_logits, const at::Tensor& points,
                     const NormalizedTargets& gt, const MatcherOptions& opt) {
  TORCH_CHECK(cls_logits.dim() == 2 && points.dim() == 3 && points.size(0) == cls_logits.size(0),
              "match_cost: expected cls_logits [Q, C] and points [Q, P, 2], got ",
              cls_logits.sizes(), " and ", points.sizes());
  const at::NoGradGuard no_grad;
  const int64_t q = cls_logits.size(0);
  const int64_t g = gt.size();
  MatchCost mc;
  if (g == 0) {
    mc.total = at::zeros({q, 0});
    mc.best_ordering = at::zeros({q, 0}, at::kLong);
    return mc;
  }
  TORCH_CHECK(gt.points.size(2) == points.size(1), "match_cost: expected GT with ", points.size(1),
              " points, got ", gt.points.size(2));
  // Focal cost at the GT class (mmdet FocalLossCost).
  const auto prob = cls_logits.detach()
                        .to(at::kFloat)
                        .sigmoid()
                        .index_select(1, gt.labels.to(cls_logits.device()));
  const auto neg = -(1 - prob + opt.eps).log() * (1 - opt.alpha) * prob.pow(opt.gamma);
  const auto pos = -(prob + opt.eps).log() * opt.alpha * (1 - prob).pow(opt.gamma);
  const auto cls_cost = (pos - neg) * opt.cls_weight;  // [Q, G]
  // Ordered point L1 over every ordering: [Q, G, S].
  // cdist over the flattened 2P-vectors avoids a [Q, G, S, 2P] intermediate.
  const int64_t s = gt.points.size(1);
  const auto pred = points.detach().to(at::kFloat).reshape({q, -1});
  const auto tgt = gt.points.to(pred.device()).reshape({g * s, -1});
  auto pts_cost = at::cdist(pred, tgt, 1.0).reshape({q, g, s});
  pts_cost.masked_fill_(gt.valid.to(pts_cost.device()).logical_not().unsqueeze(0),
                        std::numeric_limits<float>::infinity());
  auto [best, best_idx] = pts_cost.min(-1);
  mc.total = cls_cost + best * opt.pts_weight;
  mc.best_ordering = best_idx;
  return mc;
}

Match match_instances(const at::Tensor& cls_logits, const at::Tensor& points,
                      const NormalizedTargets& gt, const MatcherOptions& opt) {
  const auto mc = match_cost(cls_logits, points, gt, opt);
  const int64_t q = mc.total.size(0), g = mc.total.size(1);
  const auto cost_d = mc.total.to(at::kDouble).contiguous().cpu();
  const auto a = assignment::solve(cost_d.data_ptr<double>(), q, g);
  std::vector<int64_t> pi, gi;
  for (int64_t r = 0; r < q; ++r) {
    const int64_t c = a.row_to_col[static_cast<size_t>(r)];
    if (c < 0) continue;
    pi.push_back(r);
    gi.push_back(c);
  }
  Match m;
  const auto n = static_cast<int64_t>(pi.size());
  if (n == 0) {
    m.pred_idx = at::zeros({0}, at::kLong);
    m.gt_idx = at::zeros({0}, at::kLong);
    m.ordering = at::zeros({0}, at::kLong);
    m.cost = at::zeros({0});
    return m;
  }
  m.pred_idx = at::tensor(pi, at::kLong);
  m.gt_idx = at::tensor(gi, at::kLong);
  const auto cpu_total = mc.total.cpu();
  const auto cpu_order = mc.best_ordering.cpu();
  m.ordering = cpu_order.index({m.pred_idx, m.gt_idx});
  m.cost = cpu_total.index({m.pred_idx, m.gt_idx});
  return m;
}

std::vector<std::vector<Match>> match_layers(const at::Tensor& cls_logits, const at::Tensor& points,
                                             const std::vector<NormalizedTargets>& targets,
                                             const MatcherOptions& opt) {
  TORCH_CHECK(cls_logits.dim() == 4 && points.dim() == 5,
              "match_layers: expected cls_logits [L, B, Q, C] and points [L, B, Q, P, 2], got ",
              cls_logits.sizes(), " and ", points.sizes());
  TORCH_CHECK(static_cast<int64_t>(targets.size()) == cls_logits.size(1), "match_layers: expected ",
              cls_logits.size(1), " targets, got ", targets.size());
  // One device → host copy for all layers; the per-pair costs are small.
  const auto cls = cls_logits.detach().to(at::kCPU, at::kFloat);
  const auto pts = points.detach().to(at::kCPU, at::kFloat);
  std::vector<std::vector<Match>> out(static_cast<size_t>(cls.size(0)));
  for (int64_t l = 0; l < cls.size(0); ++l) {
    for (int64_t b = 0; b < cls.size(1); ++b) {
      NormalizedTargets t = targets[static_cast<size_t>(b)];
      t.labels = t.labels.cpu();
      t.points = t.points.cpu();
      t.valid = t.valid.cpu();
      out[static_cast<size_t>(l)].push_back(match_instances(cls[l][b], pts[l][b], t, opt));
    }
  }
  return out;
}

}  // namespace dtcl::losses
