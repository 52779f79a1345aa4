#include "losses/criterion_terms.h"

#include <algorithm>
#include <string>

#include "core/error.h"
#include "losses/depth_loss.h"
#include "losses/seg_loss.h"
#include "losses/vppsm_loss.h"

namespace dtcl::losses {
namespace {

// Hungarian matching and the detection loss of every decoder layer, each
// layer weighted by layer_weights[l] × `weight` and divided by the step's
// positive count `num_pos`. The terms are added as d<l>.loss_cls ... (the
// last layer without prefix) with `suffix` appended; returns the matching.
std::vector<std::vector<Match>> detection_layers(const CriterionOptions& opt, const at::Tensor& cls,
                                                 const at::Tensor& pts,
                                                 const std::vector<NormalizedTargets>& gts,
                                                 double weight, double num_pos,
                                                 const std::string& suffix, LossTerms& out) {
  const auto& c = opt.loss;
  const int64_t n_layers = cls.size(0);
  MatcherOptions mo{c.match_cls_weight, c.match_pts_weight, c.focal_alpha, c.focal_gamma};
  auto matches = match_layers(cls, pts, gts, mo);
  for (int64_t l = 0; l < n_layers; ++l) {
    DetectionLossOptions d{c.cls_weight,  c.pts_weight,  c.dir_weight,
                           c.focal_alpha, c.focal_gamma, l > 0 || c.first_layer_dir,
                           opt.range};
    const double lw =
        weight * (c.layer_weights.empty() ? 1.0 : c.layer_weights.at(static_cast<size_t>(l)));
    auto t = detection_loss(cls[l], pts[l], matches[static_cast<size_t>(l)], gts, num_pos, d);
    const std::string p = l + 1 == n_layers ? "" : "d" + std::to_string(l) + ".";
    out.add(p + "loss_cls" + suffix, t.cls * lw);
    out.add(p + "loss_pts" + suffix, t.pts * lw);
    out.add(p + "loss_dir" + suffix, t.dir * lw);
  }
  return matches;
}

void require_input(bool ok, const char* section, const char* what) {
  DTCL_CHECK(ok, ErrorKind::kRuntime, section, what);
}

// A term reading the criterion's options (owned by the Criterion, which
// outlives its terms).
class OptionsTerm : public LossTerm {
 public:
  explicit OptionsTerm(const CriterionOptions& o) : opt_(o) {}

 protected:
  const CriterionOptions& opt_;
};

class DetectionTerm : public OptionsTerm {
 public:
  using OptionsTerm::OptionsTerm;
  const char* section() const override { return "loss"; }
  void add(const StepInputs& in, CriterionOutput& out) override {
    const auto& p = in.pred;
    require_input(p.cls_logits.defined() && p.cls_logits.dim() == 4 && p.points.defined() &&
                      p.points.dim() == 5,
                  section(), "expected cls_logits [L, B, Q, C] and points [L, B, Q, P, 2]");
    DTCL_CHECK(p.cls_logits.size(3) == opt_.num_classes, ErrorKind::kRuntime, section(),
               "expected ", opt_.num_classes, " classes, the model predicts ",
               p.cls_logits.size(3));
    DTCL_CHECK(opt_.loss.layer_weights.empty() ||
                   static_cast<int64_t>(opt_.loss.layer_weights.size()) == p.cls_logits.size(0),
               ErrorKind::kRuntime, "loss.layer_weights", "expected ", p.cls_logits.size(0),
               " weights (one per decoder layer), got ", opt_.loss.layer_weights.size());
    out.matches = detection_layers(opt_, p.cls_logits, p.points, in.gts, 1.0, in.norm.num_pos, "",
                                   out.losses);
  }
};

class OneToManyTerm : public OptionsTerm {
 public:
  using OptionsTerm::OptionsTerm;
  const char* section() const override { return "loss.one2many"; }
  void add(const StepInputs& in, CriterionOutput& out) override {
    require_input(in.pred.o2m_cls_logits.defined() && in.pred.o2m_points.defined(), section(),
                  "the forward produced no one-to-many predictions (training-mode forward "
                  "with model.hybrid.num_queries > 0)");
    const auto& c = opt_.loss.one2many;
    std::vector<NormalizedTargets> rep;
    for (const auto& g : in.gts) rep.push_back(repeat_targets(g, c.repeats));
    out.o2m_matches = detection_layers(opt_, in.pred.o2m_cls_logits, in.pred.o2m_points, rep,
                                       c.weight, in.norm.num_pos_o2m, "_one2many", out.losses);
  }
};

class VppsmTerm : public OptionsTerm {
 public:
  using OptionsTerm::OptionsTerm;
  const char* section() const override { return "loss.vppsm"; }
  void add(const StepInputs& in, CriterionOutput& out) override {
    const auto& p = in.pred;
    const auto& tg = in.batch.current.targets;
    const auto& c = opt_.loss.vppsm;
    require_input(p.instance_maps.defined() && p.semantic_logits.defined(), section(),
                  "the forward produced no VPPSM maps (model.vppsm.enabled)");
    require_input(!tg.instance_masks.empty() && tg.semantic_mask.defined(), section(),
                  "the batch has no raster targets (data.rasters)");
    const double w = in.sample_weight;
    instance_terms(p.instance_maps, p.weighted_instance_maps, tg.instance_masks, w, "", out.losses);
    if (p.o2m_instance_maps.defined()) {
      instance_terms(p.o2m_instance_maps, p.o2m_weighted_instance_maps, tg.instance_masks,
                     opt_.loss.one2many.weight * w, "_one2many", out.losses);
    }
    out.losses.add("loss_vppsm_seg",
                   semantic_ce_loss(p.semantic_logits, tg.semantic_mask, c.seg_class_weights) *
                       (c.seg_weight * w));
  }

 private:
  // The discriminative loss on the maps and, with the weight module, on
  // H_w(maps) — the maps top-k reads, whose only gradient this is — each
  // half-weighted so the term keeps the paper's scale.
  void instance_terms(const at::Tensor& maps, const at::Tensor& weighted,
                      const std::vector<at::Tensor>& masks, double weight,
                      const std::string& suffix, LossTerms& out) const {
    const auto& c = opt_.loss.vppsm;
    auto d = discriminative_loss(maps, masks, c.delta_v, c.delta_d);
    if (weighted.defined()) {
      const auto dw = discriminative_loss(weighted, masks, c.delta_v, c.delta_d);
      d.var = 0.5 * (d.var + dw.var);
      d.dist = 0.5 * (d.dist + dw.dist);
    }
    out.add("loss_ins_var" + suffix, d.var * (c.var_weight * weight));
    out.add("loss_ins_dist" + suffix, d.dist * (c.dist_weight * weight));
  }
};

void require_history(const StepInputs& in, const char* section) {
  require_input(!in.history.empty(), section,
                "is on but the step forwarded no history frame (data.history_frames)");
  DTCL_CHECK(in.batch.history.size() >= in.history.size() &&
                 in.batch.history2current_se2.defined() &&
                 in.batch.history2current_se2.size(1) >= static_cast<int64_t>(in.history.size()),
             ErrorKind::kRuntime, section, "got ", in.history.size(),
             " history predictions for a batch with ", in.batch.history.size(), " history frames");
}

class AifclTerm : public OptionsTerm {
 public:
  AifclTerm(const CriterionOptions& o, AifclMemory* memory) : OptionsTerm(o), memory_(memory) {}
  const char* section() const override { return "loss.aifcl"; }
  void add(const StepInputs& in, CriterionOutput& out) override {
    require_history(in, section());
    const auto& c = opt_.loss;
    require_input(in.pred.embeddings.defined(), section(),
                  "the forward produced no contrastive embeddings (model.contrastive_dims)");
    const int64_t b_size = in.pred.cls_logits.size(1);
    MatcherOptions mo{c.match_cls_weight, c.match_pts_weight, c.focal_alpha, c.focal_gamma};
    std::vector<AifclInputs> frames;
    for (size_t k = 0; k < in.history.size(); ++k) {
      const auto& h = in.history[k];
      require_input(h.embeddings.defined(), section(), "a history frame has no embeddings");
      const auto h_cls = h.cls_logits[-1].detach();
      const auto h_pts = h.points[-1].detach();
      const auto h_gts = prepare_targets(in.batch.history[k].targets, b_size, opt_.range);
      std::vector<Match> h_matches;
      for (int64_t b = 0; b < b_size; ++b) {
        h_matches.push_back(
            match_instances(h_cls[b].cpu(), h_pts[b].cpu(), h_gts[static_cast<size_t>(b)], mo));
      }
      frames.push_back(aifcl_instances(h_pts, h.embeddings.detach(), h_matches, h_gts, opt_.range));
    }
    const auto his = merge_history_frames(frames, in.batch.history2current_se2);
    const auto cur = aifcl_instances(in.pred.points[-1], in.pred.embeddings, out.matches.back(),
                                     in.gts, opt_.range);
    const auto eye = at::eye(3).expand({b_size, 3, 3});
    AifclOptions ao{c.aifcl.max_v, c.aifcl.num_negatives, c.aifcl.radius, c.aifcl.memory_bank};
    out.losses.add("loss_cst", aifcl_loss(cur, his, eye, opt_.num_classes, ao, memory_,
                                          in.record ? &out.record.aifcl_trace : nullptr) *
                                   (c.aifcl.weight * in.sample_weight));
    if (in.record) {
      out.record.aifcl_current = cur;
      out.record.aifcl_history = his;
    }
  }

 private:
  AifclMemory* memory_;
};

class MclTerm : public OptionsTerm {
 public:
  explicit MclTerm(const CriterionOptions& o)
      : OptionsTerm(o),
        grid_{o.range.xmin, o.range.ymin, o.loss.mcl.resolution, o.loss.mcl.canvas.at(0),
              o.loss.mcl.canvas.at(1)} {}
  const char* section() const override { return "loss.mcl"; }
  void add(const StepInputs& in, CriterionOutput& out) override {
    require_history(in, section());
    const auto& c = opt_.loss.mcl;
    const OccupancyOptions oo{c.threshold, c.sigma};
    const auto cur =
        class_occupancy(in.pred.cls_logits[-1], in.pred.points[-1], opt_.range, grid_, oo);
    // Eq. 18: the discrepancy with every history frame, each warped by its
    // own SE(2) motion into the current frame.
    at::Tensor sum;
    for (size_t k = 0; k < in.history.size(); ++k) {
      const auto& h = in.history[k];
      at::Tensor his;
      {
        const at::NoGradGuard no_grad;
        his = class_occupancy(h.cls_logits[-1].detach(), h.points[-1].detach(), opt_.range, grid_,
                              oo);
      }
      const auto se2 = in.batch.history2current_se2.select(1, static_cast<int64_t>(k));
      const auto w = warp_to_current(his, se2.to(his.device()), grid_);
      const auto d = occupancy_discrepancy(w.grid, cur, w.valid, c.variant);
      if (in.record) {
        out.record.mcl_history.push_back(w.grid.detach());
        out.record.mcl_valid.push_back(w.valid);
      }
      sum = sum.defined() ? sum + d : d;
    }
    if (in.record) out.record.mcl_current = cur.detach();
    out.losses.add("loss_mo", sum * (c.weight * in.sample_weight));
  }

 private:
  OccupancyGrid grid_;
};

class DepthTerm : public OptionsTerm {
 public:
  using OptionsTerm::OptionsTerm;
  const char* section() const override { return "loss.depth"; }
  void add(const StepInputs& in, CriterionOutput& out) override {
    const auto& c = opt_.loss.depth;
    const auto& pd = in.pred.depth;
    require_input(pd.defined(), section(), "the forward produced no depth (LSS view transformer)");
    require_input(in.batch.current.depth.defined(), section(),
                  "the batch has no LiDAR depth targets (data.depth)");
    const int64_t bins = pd.size(2);
    const auto t =
        depth_targets(in.batch.current.depth, pd.size(3), pd.size(4), c.dmin, c.step, bins);
    out.losses.add("loss_depth",
                   depth_loss(pd, t, c.form).normalized() * (c.weight * in.sample_weight));
  }
};

// MapTRv2's auxiliary segmentation BCE (losses/seg_loss.h): the BEV term on
// pred.seg against targets.bev_seg_mask, the perspective one on
// pred.pv_seg against targets.pv_seg_mask. Only the one-to-one forward has
// these outputs; MapTRv2's one-to-many loss call gets seg = None.
class SegTerm : public OptionsTerm {
 public:
  SegTerm(const CriterionOptions& o, bool pv) : OptionsTerm(o), pv_(pv) {}
  const char* section() const override { return pv_ ? "loss.pv_seg" : "loss.seg"; }
  void add(const StepInputs& in, CriterionOutput& out) override {
    const auto& c = pv_ ? opt_.loss.pv_seg : opt_.loss.seg;
    const auto& logits = pv_ ? in.pred.pv_seg : in.pred.seg;
    const auto& mask =
        pv_ ? in.batch.current.targets.pv_seg_mask : in.batch.current.targets.bev_seg_mask;
    require_input(logits.defined(), section(),
                  pv_ ? "the forward produced no perspective segmentation (model.aux_seg.pv, "
                        "training-mode forward)"
                      : "the forward produced no BEV segmentation (model.aux_seg.bev, "
                        "training-mode forward)");
    require_input(mask.defined(), section(),
                  pv_ ? "the batch has no perspective segmentation masks (data.aux_seg.pv)"
                      : "the batch has no BEV segmentation masks (data.aux_seg.bev)");
    const int64_t class_dim = pv_ ? 2 : 1;
    const auto t = seg_targets(mask, logits.size(class_dim), class_dim);
    DTCL_CHECK(t.sizes() == logits.sizes(), ErrorKind::kRuntime, section(), "the masks ", t.sizes(),
               " do not match the logits ", logits.sizes(),
               pv_ ? " (data.aux_seg.pv_down_sample must be the stride of the last FPN level)"
                   : " (data.bev_h x data.bev_w must be the BEV grid)");
    // SimpleLoss's mean over the micro-batch's elements, weighted as a
    // per-sample mean of the step.
    out.losses.add(
        pv_ ? "loss_pv_seg" : "loss_seg",
        seg_bce_loss(logits, t, c.pos_weight).normalized() * (c.weight * in.sample_weight));
  }

 private:
  bool pv_;
};

}  // namespace

std::vector<NormalizedTargets> prepare_targets(const data::MapTargets& t, int64_t b_size,
                                               const Range2d& range) {
  std::vector<NormalizedTargets> out;
  for (int64_t b = 0; b < b_size; ++b) {
    const auto i = static_cast<size_t>(b);
    const at::Tensor labels = i < t.labels.size() ? t.labels[i] : at::Tensor();
    const at::Tensor points = i < t.points.size() ? t.points[i] : at::Tensor();
    out.push_back(normalize_targets(labels, points, range));
  }
  return out;
}

std::vector<std::unique_ptr<LossTerm>> make_loss_terms(const CriterionOptions& opt,
                                                       AifclMemory* memory) {
  const auto& c = opt.loss;
  std::vector<std::unique_ptr<LossTerm>> terms;
  terms.push_back(std::make_unique<DetectionTerm>(opt));
  if (c.one2many.enabled) terms.push_back(std::make_unique<OneToManyTerm>(opt));
  if (c.vppsm.enabled) terms.push_back(std::make_unique<VppsmTerm>(opt));
  if (c.aifcl.enabled) terms.push_back(std::make_unique<AifclTerm>(opt, memory));
  if (c.mcl.enabled) terms.push_back(std::make_unique<MclTerm>(opt));
  if (c.depth.enabled) terms.push_back(std::make_unique<DepthTerm>(opt));
  if (c.seg.enabled) terms.push_back(std::make_unique<SegTerm>(opt, false));
  if (c.pv_seg.enabled) terms.push_back(std::make_unique<SegTerm>(opt, true));
  return terms;
}

}  // namespace dtcl::losses
