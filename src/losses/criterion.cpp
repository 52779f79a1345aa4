#include "losses/criterion.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "losses/depth_loss.h"
#include "losses/vppsm_loss.h"

namespace dtcl::losses {
namespace {

std::vector<NormalizedTargets> prepare_targets(const data::MapTargets& t, int64_t b_size,
                                               const PointRange& range) {
  std::vector<NormalizedTargets> out;
  for (int64_t b = 0; b < b_size; ++b) {
    const auto i = static_cast<size_t>(b);
    const at::Tensor labels = i < t.labels.size() ? t.labels[i] : at::Tensor();
    const at::Tensor points = i < t.points.size() ? t.points[i] : at::Tensor();
    out.push_back(normalize_targets(labels, points, range));
  }
  return out;
}

void add(at::Tensor& total, const at::Tensor& term) {
  if (term.defined()) total = total.defined() ? total + term : term;
}

bool close_to(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b)); }

}  // namespace

void LossTerms::for_each(
    const std::function<void(const std::string&, const at::Tensor&)>& fn) const {
  auto emit = [&](const std::vector<DetectionTerms>& ls, const std::string& prefix) {
    for (size_t l = 0; l < ls.size(); ++l) {
      const std::string p = prefix + (l + 1 == ls.size() ? "" : "d" + std::to_string(l) + ".");
      if (ls[l].cls.defined()) fn(p + "loss_cls", ls[l].cls);
      if (ls[l].pts.defined()) fn(p + "loss_pts", ls[l].pts);
      if (ls[l].dir.defined()) fn(p + "loss_dir", ls[l].dir);
    }
  };
  emit(layers, "");
  emit(o2m_layers, "o2m.");
  if (ins_var.defined()) fn("loss_ins_var", ins_var);
  if (ins_dist.defined()) fn("loss_ins_dist", ins_dist);
  if (seg.defined()) fn("loss_seg", seg);
  if (cst.defined()) fn("loss_cst", cst);
  if (mo.defined()) fn("loss_mo", mo);
  if (depth.defined()) fn("loss_depth", depth);
}

Criterion::Criterion(CriterionOptions opt) : opt_(std::move(opt)) {
  const auto& m = opt_.loss.mcl;
  grid_ = OccupancyGrid{opt_.range.xmin, opt_.range.ymin, m.resolution, m.canvas.at(0),
                        m.canvas.at(1)};
  if (m.enabled) {
    const double h = opt_.range.height() / m.resolution;
    const double w = opt_.range.width() / m.resolution;
    DTCL_CHECK(close_to(m.canvas[0], h) && close_to(m.canvas[1], w), ErrorKind::kConfig,
               "loss.mcl.canvas", "expected [", h, ", ", w, "] to cover the range at ",
               m.resolution, " m, got [", m.canvas[0], ", ", m.canvas[1], "]");
  }
  const auto& sw = opt_.loss.vppsm.seg_class_weights;
  DTCL_CHECK(!opt_.loss.vppsm.enabled || static_cast<int64_t>(sw.size()) == opt_.num_classes + 1,
             ErrorKind::kConfig, "loss.vppsm.seg_class_weights", "expected ",
             opt_.num_classes + 1, " weights (background first), got ", sw.size());
}

std::vector<DetectionTerms> Criterion::detection_layers(
    const at::Tensor& cls, const at::Tensor& pts, const std::vector<NormalizedTargets>& gts,
    double weight, std::vector<std::vector<Match>>* matches_out, double* num_pos_out) const {
  const auto& c = opt_.loss;
  const int64_t n_layers = cls.size(0);
  DTCL_CHECK(c.layer_weights.empty() || static_cast<int64_t>(c.layer_weights.size()) == n_layers,
             ErrorKind::kConfig, "loss.layer_weights", "expected ", n_layers,
             " weights (one per decoder layer), got ", c.layer_weights.size());
  MatcherOptions mo{c.match_cls_weight, c.match_pts_weight, c.focal_alpha, c.focal_gamma};
  auto matches = match_layers(cls, pts, gts, mo);
  double local_pos = 0;
  for (const auto& m : matches.back()) local_pos += static_cast<double>(m.size());
  const double reduced = opt_.reduce_num_pos ? opt_.reduce_num_pos(local_pos) : local_pos;
  const double num_pos = std::max(1.0, reduced);
  std::vector<DetectionTerms> out;
  for (int64_t l = 0; l < n_layers; ++l) {
    DetectionLossOptions d{c.cls_weight, c.pts_weight, c.dir_weight, c.focal_alpha,
                           c.focal_gamma, l > 0 || c.first_layer_dir, opt_.range};
    const double lw =
        weight * (c.layer_weights.empty() ? 1.0 : c.layer_weights[static_cast<size_t>(l)]);
    auto t = detection_loss(cls[l], pts[l], matches[static_cast<size_t>(l)], gts, num_pos, d);
    out.push_back({t.cls * lw, t.pts * lw, t.dir * lw});
  }
  if (matches_out) *matches_out = std::move(matches);
  if (num_pos_out) *num_pos_out = num_pos;
  return out;
}

LossTerms Criterion::operator()(const models::MapPredictions& pred,
                                const models::MapPredictions* history,
                                const data::Batch& batch) {
  const auto& c = opt_.loss;
  TORCH_CHECK(pred.cls_logits.defined() && pred.cls_logits.dim() == 4 && pred.points.defined() &&
                  pred.points.dim() == 5,
              "Criterion: expected cls_logits [L, B, Q, C] and points [L, B, Q, P, 2]");
  TORCH_CHECK(pred.cls_logits.size(3) == opt_.num_classes, "Criterion: expected ",
              opt_.num_classes, " classes, got ", pred.cls_logits.size(3));
  const int64_t b_size = pred.cls_logits.size(1);
  LossTerms out;
  const auto gts = prepare_targets(batch.current.targets, b_size, opt_.range);
  out.layers = detection_layers(pred.cls_logits, pred.points, gts, 1.0, &out.matches, &out.num_pos);

  if (c.one2many.enabled && pred.o2m_cls_logits.defined() && pred.o2m_points.defined()) {
    std::vector<NormalizedTargets> rep;
    for (const auto& g : gts) rep.push_back(repeat_targets(g, c.one2many.repeats));
    out.o2m_layers = detection_layers(pred.o2m_cls_logits, pred.o2m_points, rep,
                                      c.one2many.weight, nullptr, nullptr);
  }

  const auto& tg = batch.current.targets;
  if (c.vppsm.enabled && pred.instance_maps.defined() && !tg.instance_masks.empty()) {
    const auto d = discriminative_loss(pred.instance_maps, tg.instance_masks, c.vppsm.delta_v,
                                       c.vppsm.delta_d);
    out.ins_var = d.var * c.vppsm.var_weight;
    out.ins_dist = d.dist * c.vppsm.dist_weight;
  }
  if (c.vppsm.enabled && pred.semantic_logits.defined() && tg.semantic_mask.defined()) {
    out.seg = semantic_ce_loss(pred.semantic_logits, tg.semantic_mask,
                               c.vppsm.seg_class_weights) *
              c.vppsm.seg_weight;
  }

  const bool has_history = history != nullptr && history->cls_logits.defined() &&
                           !batch.history.empty() && batch.history2current_se2.defined();
  if (has_history) {
    const auto se2 = batch.history2current_se2.select(1, 0);  // the frame one step back
    const auto h_cls = history->cls_logits[-1].detach();
    const auto h_pts = history->points[-1].detach();
    if (c.aifcl.enabled && pred.embeddings.defined() && history->embeddings.defined()) {
      const auto h_gts = prepare_targets(batch.history[0].targets, b_size, opt_.range);
      MatcherOptions mo{c.match_cls_weight, c.match_pts_weight, c.focal_alpha, c.focal_gamma};
      std::vector<Match> h_matches;
      for (int64_t b = 0; b < b_size; ++b) {
        h_matches.push_back(match_instances(h_cls[b].cpu(), h_pts[b].cpu(),
                                            h_gts[static_cast<size_t>(b)], mo));
      }
      const auto cur = aifcl_instances(pred.points[-1], pred.embeddings, out.matches.back(), gts,
                                       opt_.range);
      const auto his = aifcl_instances(h_pts, history->embeddings.detach(), h_matches, h_gts,
                                       opt_.range);
      AifclOptions ao{c.aifcl.max_v, c.aifcl.num_negatives, c.aifcl.radius, c.aifcl.memory_bank};
      out.cst = aifcl_loss(cur, his, se2, opt_.num_classes, ao, &memory_) * c.aifcl.weight;
    }
    if (c.mcl.enabled) {
      const OccupancyOptions oo{c.mcl.threshold, c.mcl.sigma};
      const auto cur = class_occupancy(pred.cls_logits[-1], pred.points[-1], opt_.range, grid_, oo);
      at::Tensor his;
      {
        const at::NoGradGuard no_grad;
        his = class_occupancy(h_cls, h_pts, opt_.range, grid_, oo);
      }
      const auto w = warp_to_current(his, se2.to(his.device()), grid_);
      out.mo = occupancy_discrepancy(w.grid, cur, w.valid, c.mcl.variant) * c.mcl.weight;
    }
  }

  if (c.depth.enabled && pred.depth.defined() && batch.current.depth.defined()) {
    const int64_t bins = pred.depth.size(2);
    const int64_t expect = std::llround((c.depth.dmax - c.depth.dmin) / c.depth.step);
    DTCL_CHECK(bins == expect, ErrorKind::kConfig, "loss.depth", "expected ", expect,
               " depth bins from dmin/dmax/step, the model predicts ", bins);
    const auto t = depth_targets(batch.current.depth, pred.depth.size(3), pred.depth.size(4),
                                 c.depth.dmin, c.depth.step, bins);
    out.depth = depth_loss(pred.depth, t) * c.depth.weight;
  }

  out.for_each([&](const std::string& name, const at::Tensor& v) {
    const double x = v.detach().item<double>();
    DTCL_CHECK(std::isfinite(x), ErrorKind::kRuntime, name, "non-finite loss value ", x);
    add(out.total, v);
  });
  if (!out.total.defined()) out.total = pred.cls_logits.sum() * 0.0;
  return out;
}

}  // namespace dtcl::losses
