// Loss configuration (the `loss:` section of a config file).
//
// Defaults follow the paper (spec decision 2); every number the release
// hard-codes is a key so a config can reproduce it (values in brackets
// below are the release's, model.md §5.7–§9):
//
//   loss:
//     cls_weight: 2.0            # λ1
//     layer_weights: [0.1, 1, 1, 1, 1, 1]   # release: layer 0 at 0.1
//     first_layer_dir: false                # release: no d0 direction loss
//     aifcl: {max_v: 6, memory_bank: true}  # release numbers
//     mcl: {resolution: 0.3, canvas: [200, 100], variant: l1, weight: 0.1}
#pragma once

#include <vector>

#include "core/config/schema.h"

namespace dtcl::losses {

/// The map-occupancy (MCL) discrepancy between warped history and current
/// occupancy grids (the paper's MO-loss ablation table).
enum class MclVariant { kL1, kDice, kIou };
DTCL_CONFIG_ENUM(MclVariant, {MclVariant::kL1, "l1"}, {MclVariant::kDice, "dice"},
                 {MclVariant::kIou, "iou"})

/// How the LSS depth BCE is reduced (losses/depth_loss.h).
enum class DepthLossForm {
  kAllBins,  ///< every bin of a foreground cell (BEVDepth; spec/model.md §3.3)
  kTrueBin,  ///< only the true bin of a foreground cell (MapTRv2 get_depth_loss)
};
DTCL_CONFIG_ENUM(DepthLossForm, {DepthLossForm::kAllBins, "all_bins"},
                 {DepthLossForm::kTrueBin, "true_bin"})

/// One-to-many hybrid matching (MapTRv2, decision 6).
struct OneToManyLossConfig {
  bool enabled = false;  ///< needs model.hybrid.num_queries > 0
  double weight = 1.0;   ///< λ of the one-to-many branch
  int repeats = 6;       ///< K: GT repeated K times for the o2m matching

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "one-to-many branch loss on/off");
    v("weight", weight, "one-to-many loss weight");
    v("repeats", repeats, "K, ground-truth repeats");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "weight", weight, 0);
    config::require_min(k / "repeats", repeats, 1);
  }
};

/// VPPSM supervision: discriminative instance-map loss + semantic CE (§5.7).
struct VppsmLossConfig {
  bool enabled = true;
  double var_weight = 1.0;   ///< λc, pull term
  double dist_weight = 0.1;  ///< λd, push term [release: 1.0]
  double delta_v = 0.5;      ///< pull hinge δ_v
  double delta_d = 3.0;      ///< push hinge: centres closer than this are pushed apart
  double seg_weight = 0.1;   ///< semantic CE weight [release: 1 × 0.1]
  /// CE class weights, background first (size = classes + 1).
  std::vector<double> seg_class_weights{1.0, 3.0, 3.0, 3.0};

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "VPPSM instance + semantic losses on/off");
    v("var_weight", var_weight, "discriminative pull weight (lambda_c)");
    v("dist_weight", dist_weight, "discriminative push weight (lambda_d)");
    v("delta_v", delta_v, "pull margin");
    v("delta_d", delta_d, "push margin between instance centres");
    v("seg_weight", seg_weight, "semantic cross-entropy weight");
    v("seg_class_weights", seg_class_weights, "CE weights, background first");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "var_weight", var_weight, 0);
    config::require_min(k / "dist_weight", dist_weight, 0);
    config::require_min(k / "delta_v", delta_v, 0);
    config::require_above(k / "delta_d", delta_d, 0);
    config::require_min(k / "seg_weight", seg_weight, 0);
    config::require(!seg_class_weights.empty(), k / "seg_class_weights",
                    "needs one weight per class plus background");
  }
};

/// AIFCL, decision 4 (paper Algorithm 1, Eq. 11–14).
struct AifclLossConfig {
  bool enabled = true;
  double weight = 0.1;    ///< λa
  int max_v = 3;          ///< v per class, best instance score first [release: 6]
  int num_negatives = 5;  ///< negatives per other label
  double radius = 2.0;    ///< metres: positive must lie this close (after ego motion)
  /// Also draw negatives from the previous step's v embeddings (release's
  /// MemoryBank); needs an AifclMemory the trainer keeps across steps.
  bool memory_bank = false;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "contrastive loss on/off");
    v("weight", weight, "contrastive loss weight (lambda_a)");
    v("max_v", max_v, "max v embeddings per class");
    v("num_negatives", num_negatives, "negatives per other label");
    v("radius", radius, "positive search radius in metres");
    v("memory_bank", memory_bank, "add last step's embeddings as negatives");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "weight", weight, 0);
    config::require_min(k / "max_v", max_v, 1);
    config::require_min(k / "num_negatives", num_negatives, 1);
    config::require_above(k / "radius", radius, 0);
  }
};

/// MCL, decision 5 (paper §III-C).
struct MclLossConfig {
  bool enabled = true;
  double weight = 1.0;       ///< λb
  double resolution = 0.15;  ///< metres per cell
  /// Canvas [H, W] cells; H spans y, W spans x. Must cover the range at
  /// `resolution` (checked at load against data.pc_range).
  std::vector<int> canvas{400, 200};
  double threshold = 0.4;  ///< class probability for an instance to be drawn
  MclVariant variant = MclVariant::kL1;
  double sigma = 0.15;  ///< metres, soft line half-width of the rasteriser

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "map-occupancy loss on/off");
    v("weight", weight, "map-occupancy loss weight (lambda_b)");
    v("resolution", resolution, "metres per grid cell");
    v("canvas", canvas, "[H, W] grid cells");
    v("threshold", threshold, "min class probability of a drawn instance");
    v("variant", variant, "l1 | dice | iou");
    v("sigma", sigma, "soft rasteriser width in metres");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "weight", weight, 0);
    config::require_above(k / "resolution", resolution, 0);
    config::require(canvas.size() == 2 && canvas[0] > 0 && canvas[1] > 0, k / "canvas",
                    "expected [H, W] with H, W > 0");
    config::require(threshold >= 0 && threshold <= 1, k / "threshold", "must be in [0, 1], got ",
                    threshold);
    config::require_above(k / "sigma", sigma, 0);
  }
};

/// LSS depth supervision (model.md §3.3).
struct DepthLossConfig {
  bool enabled = false;  ///< needs the LSS view transformer and data.depth
  double weight = 3.0;
  double dmin = 1.0;   ///< first bin start (m)
  double dmax = 35.0;  ///< last bin end (m)
  double step = 0.5;   ///< bin width (m)
  DepthLossForm form = DepthLossForm::kAllBins;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "depth loss on/off (LSS only)");
    v("form", form,
      "all_bins (every bin of a foreground cell) | true_bin (MapTRv2: the true bin only)");
    v("weight", weight, "depth loss weight");
    v("dmin", dmin, "depth bins start, metres");
    v("dmax", dmax, "depth bins end, metres");
    v("step", step, "depth bin width, metres");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "weight", weight, 0);
    config::require_above(k / "step", step, 0);
    config::require(dmax > dmin, k / "dmax", "must be > dmin, got ", dmax);
  }
};

/// MapTRv2's auxiliary segmentation losses (maptrv2_head.py loss_seg /
/// loss_pv_seg, SimpleLoss = BCE-with-logits with pos_weight, element mean).
struct SegLossConfig {
  bool enabled = false;  ///< needs the model's head (model.aux_seg) and data.aux_seg
  double weight = 1.0;   ///< loss_weight
  double pos_weight = 1.0;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "loss on/off");
    v("weight", weight, "loss weight");
    v("pos_weight", pos_weight, "BCE weight of the positive (line) pixels");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "weight", weight, 0);
    config::require_above(k / "pos_weight", pos_weight, 0);
  }
};

struct LossConfig {
  double cls_weight = 2.0;    ///< λ1, focal classification
  double pts_weight = 5.0;    ///< λ2, point L1
  double dir_weight = 0.005;  ///< λ3, direction
  double focal_alpha = 0.25;
  double focal_gamma = 2.0;
  double match_cls_weight = 2.0;  ///< focal cost weight of the matcher
  double match_pts_weight = 5.0;  ///< ordered point L1 cost weight of the matcher
  /// Per decoder layer weights (index = layer, last = final). Empty = all 1.
  std::vector<double> layer_weights;
  /// Direction loss on decoder layer 0 too (release: false).
  bool first_layer_dir = true;
  OneToManyLossConfig one2many;
  VppsmLossConfig vppsm;
  AifclLossConfig aifcl;
  MclLossConfig mcl;
  DepthLossConfig depth;
  /// MapTRv2 BEV segmentation (maptrv2_nusc_r50_24ep.py: pos_weight 4.0, weight 1.0).
  SegLossConfig seg{false, 1.0, 4.0};
  /// MapTRv2 perspective segmentation (pos_weight 1.0, weight 2.0).
  SegLossConfig pv_seg{false, 2.0, 1.0};

  template <class V>
  void visit(V& v) {
    v("cls_weight", cls_weight, "focal classification weight");
    v("pts_weight", pts_weight, "point L1 weight");
    v("dir_weight", dir_weight, "direction loss weight");
    v("focal_alpha", focal_alpha, "focal alpha");
    v("focal_gamma", focal_gamma, "focal gamma");
    v("match_cls_weight", match_cls_weight, "matcher focal cost weight");
    v("match_pts_weight", match_pts_weight, "matcher point L1 cost weight");
    v("layer_weights", layer_weights, "per decoder layer weights; empty = all 1");
    v("first_layer_dir", first_layer_dir, "direction loss on decoder layer 0");
    v("one2many", one2many, "one-to-many branch");
    v("vppsm", vppsm, "VPPSM supervision");
    v("aifcl", aifcl, "contrastive loss");
    v("mcl", mcl, "map-occupancy loss");
    v("depth", depth, "LSS depth supervision");
    v("seg", seg, "MapTRv2 BEV segmentation BCE (loss_seg)");
    v("pv_seg", pv_seg, "MapTRv2 perspective segmentation BCE (loss_pv_seg)");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "cls_weight", cls_weight, 0);
    config::require_min(k / "pts_weight", pts_weight, 0);
    config::require_min(k / "dir_weight", dir_weight, 0);
    config::require(focal_alpha >= 0 && focal_alpha <= 1, k / "focal_alpha",
                    "must be in [0, 1], got ", focal_alpha);
    config::require_min(k / "focal_gamma", focal_gamma, 0);
    config::require_min(k / "match_cls_weight", match_cls_weight, 0);
    config::require_min(k / "match_pts_weight", match_pts_weight, 0);
    for (double w : layer_weights) {
      config::require(w >= 0, k / "layer_weights", "weights must be >= 0, got ", w);
    }
  }
};

}  // namespace dtcl::losses
