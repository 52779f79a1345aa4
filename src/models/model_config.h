// Model configuration (the `model:` section of a config file).
//
// One nested section per stage of the fixed topology
//   backbone → fpn → view_transformer → [temporal_fusion] → vppsm → decoder → heads.
// Nothing is stated twice: the FPN input channels come from the backbone,
// every later stage works at `embed_dims`; the class count, the model-frame
// range, the BEV grid (data.bev_h × data.bev_w, the raster the VPPSM loss
// compares with) and the camera count come from the `data:` section
// (build_model in models/dtcl_mapper.h).
//
//   model:
//     embed_dims: 256
//     backbone: {depth: 50, pretrained: /path/resnet50-19c8e357.pth}
//     view_transformer: {kind: gkt, num_layers: 1}
//     vppsm: {enabled: true, point_order: principal_axis}
#pragma once

#include <string>
#include <vector>

#include "core/config/schema.h"

namespace dtcl::models {

enum class ViewTransformerKind { kGkt, kBevFormer, kLss };
DTCL_CONFIG_ENUM(ViewTransformerKind, {ViewTransformerKind::kGkt, "gkt"},
                 {ViewTransformerKind::kBevFormer, "bevformer"}, {ViewTransformerKind::kLss, "lss"})

/// The camera geometry the LSS encoder lifts with (models/lss.h).
enum class LssGeometry {
  /// camera → model frame through each camera's own ego pose (cam2model,
  /// the projection every other encoder uses), intrinsics at the network
  /// input resolution.
  kModelFrame,
  /// MapTRv2's inputs: static camera → ego then ego → lidar (no ego motion
  /// between camera and key-frame timestamps), original intrinsics with
  /// img_aug undone first (v2 modules/encoder.py get_geometry_v1 /
  /// get_mlp_input).
  kMapTRv2,
};
DTCL_CONFIG_ENUM(LssGeometry, {LssGeometry::kModelFrame, "model_frame"},
                 {LssGeometry::kMapTRv2, "maptrv2"})

enum class PointOrder { kPrincipalAxis, kScore };
DTCL_CONFIG_ENUM(PointOrder, {PointOrder::kPrincipalAxis, "principal_axis"},
                 {PointOrder::kScore, "score"})

enum class TemporalFusionKind { kNone, kSelfAttention, kGru };
DTCL_CONFIG_ENUM(TemporalFusionKind, {TemporalFusionKind::kNone, "none"},
                 {TemporalFusionKind::kSelfAttention, "self_attention"},
                 {TemporalFusionKind::kGru, "gru"})

/// Image backbone: torchvision ResNet.
struct BackboneConfig {
  int depth = 50;       ///< 18 | 34 | 50
  int base_width = 64;  ///< stem / layer1 width (64 = torchvision; smaller for tiny models)
  /// torchvision `.pth` state dict loaded when training starts (not on
  /// resume); "" or "none" = random init (models/pretrained.h).
  std::string pretrained;
  int frozen_stages = 1;  ///< -1 none, 0 stem, k stem + layer1..k
  bool norm_eval = true;  ///< BatchNorm always uses running stats, affine frozen
  /// Frozen BatchNorms (eval mode, affine not trainable) folded into their
  /// convs in every forward, the network channels-last
  /// (ResNetOptions::fold_frozen_batchnorm): with norm_eval the training
  /// forward runs as the inference one does, gradients into the conv weights.
  bool fold_frozen_batchnorm = true;
  std::vector<int> out_indices{3};  ///< stages fed to the FPN (0 = layer1)

  template <class V>
  void visit(V& v) {
    v("depth", depth, "ResNet depth: 18 | 34 | 50");
    v("base_width", base_width, "stem / layer1 width (64 = torchvision)");
    v("pretrained", pretrained, "torchvision .pth state dict (none = random init)");
    v("frozen_stages", frozen_stages, "-1 none, 0 stem, k = stem + layer1..k");
    v("norm_eval", norm_eval, "BatchNorm in eval mode with frozen affine");
    v("fold_frozen_batchnorm", fold_frozen_batchnorm,
      "fold frozen BatchNorms into their convs in every forward (false = conv then BN)");
    v("out_indices", out_indices, "stages fed to the FPN (0 = layer1)");
  }
  void validate(const config::Key& k) const {
    config::require(depth == 18 || depth == 34 || depth == 50, k / "depth",
                    "expected 18, 34 or 50, got ", depth);
    config::require_min(k / "base_width", base_width, 4);
    config::require(frozen_stages >= -1 && frozen_stages <= 4, k / "frozen_stages",
                    "expected -1..4, got ", frozen_stages);
    config::require(!out_indices.empty(), k / "out_indices", "needs at least one stage");
    int prev = -1;
    for (int i : out_indices) {
      config::require(i > prev && i <= 3, k / "out_indices",
                      "expected increasing stage indices in 0..3, got ", i);
      prev = i;
    }
  }
};

/// The BEVFormer-style encoder GKT and BEVFormer share: temporal
/// self-attention, spatial cross-attention over pillar anchors, FFN.
struct BevEncoderConfig {
  int num_layers = 1;                      ///< encoder layers
  int num_points_in_pillar = 4;            ///< z anchors per BEV cell
  std::vector<double> z_range{-2.0, 2.0};  ///< pillar anchor z range, metres
  int ffn_dims = 512;                      ///< FFN hidden width
  double dropout = 0.1;
  bool use_can_bus = true;  ///< add can_bus MLP to the BEV queries
  int tsa_heads = 8;        ///< temporal self-attention heads
  int tsa_points = 4;       ///< temporal self-attention points

  template <class V>
  void visit_encoder(V& v) {
    v("num_layers", num_layers, "encoder layers");
    v("num_points_in_pillar", num_points_in_pillar, "z anchors per BEV cell");
    v("z_range", z_range, "[zmin, zmax] of the pillar anchors, metres");
    v("ffn_dims", ffn_dims, "encoder FFN hidden width");
    v("dropout", dropout, "encoder dropout");
    v("use_can_bus", use_can_bus, "add the can_bus MLP to the BEV queries");
    v("tsa_heads", tsa_heads, "temporal self-attention heads");
    v("tsa_points", tsa_points, "temporal self-attention sampling points");
  }
  /// Checked only for the chosen kind (ViewTransformerConfig::validate).
  void check_encoder(const config::Key& k, int embed_dims) const {
    config::require_min(k / "num_layers", num_layers, 1);
    config::require_min(k / "num_points_in_pillar", num_points_in_pillar, 1);
    config::require(z_range.size() == 2 && z_range[0] < z_range[1], k / "z_range",
                    "expected [zmin, zmax] with zmin < zmax");
    config::require(dropout >= 0 && dropout < 1, k / "dropout", "expected [0, 1), got ", dropout);
    config::require(embed_dims % tsa_heads == 0, k / "tsa_heads", "must divide embed_dims (",
                    embed_dims, "), got ", tsa_heads);
  }
};

/// GKT: geometry-guided kernel attention (MapTR's default encoder).
struct GktConfig : BevEncoderConfig {
  std::vector<int> kernel{3, 5};  ///< GKT taps (rows, cols)

  template <class V>
  void visit(V& v) {
    visit_encoder(v);
    v("kernel", kernel, "GKT kernel [rows, cols]");
  }
  void check(const config::Key& k, int embed_dims) const {
    check_encoder(k, embed_dims);
    config::require(kernel.size() == 2 && kernel[0] >= 1 && kernel[1] >= 1, k / "kernel",
                    "expected [rows, cols] >= 1");
    config::require(embed_dims % num_points_in_pillar == 0, k / "num_points_in_pillar",
                    "must divide embed_dims (GKT: one anchor per head), got ",
                    num_points_in_pillar);
  }
};

/// BEVFormer: deformable spatial cross-attention.
struct BevFormerConfig : BevEncoderConfig {
  int deform_heads = 8;   ///< spatial cross-attention heads
  int deform_points = 8;  ///< sampling points per query (split over anchors)

  template <class V>
  void visit(V& v) {
    visit_encoder(v);
    v("deform_heads", deform_heads, "bevformer cross-attention heads");
    v("deform_points", deform_points, "bevformer cross-attention points per query");
  }
  void check(const config::Key& k, int embed_dims) const {
    check_encoder(k, embed_dims);
    config::require(deform_points % num_points_in_pillar == 0, k / "deform_points",
                    "must be a multiple of num_points_in_pillar (", num_points_in_pillar, "), got ",
                    deform_points);
    config::require(embed_dims % deform_heads == 0, k / "deform_heads", "must divide embed_dims (",
                    embed_dims, "), got ", deform_heads);
  }
};

/// LSS: lift (depth distribution) - splat (BEV pooling) - shoot.
struct LssConfig {
  /// Depth bins [min, max, step] metres.
  std::vector<double> dbound{1.0, 35.0, 0.5};
  std::vector<double> z_range{-10.0, 10.0};  ///< pooling z range, metres
  int downsample = 2;                        ///< pooling grid = BEV x this, then a strided conv
  int aspp_mid = 96;                         ///< DepthNet ASPP mid channels
  bool voxel_trunc = false;  ///< MapTRv2's voxel index: truncate toward zero (not floor)
  LssGeometry geometry = LssGeometry::kModelFrame;  ///< frustum + DepthNet camera inputs

  template <class V>
  void visit(V& v) {
    v("dbound", dbound, "depth bins [min, max, step] metres");
    v("z_range", z_range, "pooling [zmin, zmax] metres");
    v("downsample", downsample, "pooling grid = BEV x this, then strided conv");
    v("aspp_mid", aspp_mid, "DepthNet ASPP mid channels");
    v("voxel_trunc", voxel_trunc,
      "voxel index truncates toward zero like MapTRv2's .long() (false = floor)");
    v("geometry", geometry,
      "camera geometry: model_frame (cam2model with ego motion) | maptrv2 (static "
      "cam2ego, ego->lidar, original intrinsics)");
  }
  void check(const config::Key& k) const {
    config::require(dbound.size() == 3 && dbound[0] > 0 && dbound[1] > dbound[0] && dbound[2] > 0,
                    k / "dbound", "expected [min > 0, max > min, step > 0]");
    config::require(z_range.size() == 2 && z_range[0] < z_range[1], k / "z_range",
                    "expected [zmin, zmax] with zmin < zmax");
    config::require(downsample == 1 || downsample == 2, k / "downsample", "expected 1 or 2, got ",
                    downsample);
  }
};

/// BEV encoder: one section per kind; only the chosen kind's is read by the
/// model and validated.
struct ViewTransformerConfig {
  ViewTransformerKind kind = ViewTransformerKind::kGkt;
  GktConfig gkt;
  BevFormerConfig bevformer;
  LssConfig lss;

  /// The encoder settings of the chosen BEVFormer-style kind (gkt or bevformer).
  const BevEncoderConfig& encoder() const {
    return kind == ViewTransformerKind::kBevFormer ? static_cast<const BevEncoderConfig&>(bevformer)
                                                   : static_cast<const BevEncoderConfig&>(gkt);
  }

  template <class V>
  void visit(V& v) {
    v("kind", kind, "gkt | bevformer | lss");
    v("gkt", gkt, "the GKT encoder (kind gkt)");
    v("bevformer", bevformer, "the BEVFormer encoder (kind bevformer)");
    v("lss", lss, "the LSS encoder (kind lss)");
    // The keys of the one-section layout this replaced.
    for (const char* k : {"num_layers", "num_points_in_pillar", "z_range", "ffn_dims", "dropout",
                          "use_can_bus", "tsa_heads", "tsa_points"}) {
      v.moved(k, k == std::string("z_range")
                     ? "gkt.z_range / bevformer.z_range (lss.z_range for LSS pooling)"
                     : (std::string("gkt.") + k + " / bevformer." + k).c_str());
    }
    v.moved("gkt_kernel", "gkt.kernel");
    v.moved("deform_heads", "bevformer.deform_heads");
    v.moved("deform_points", "bevformer.deform_points");
    v.moved("dbound", "lss.dbound");
    v.moved("lss_z_range", "lss.z_range");
    v.moved("lss_downsample", "lss.downsample");
    v.moved("lss_aspp_mid", "lss.aspp_mid");
    v.moved("lss_voxel_trunc", "lss.voxel_trunc");
    v.moved("lss_geometry", "lss.geometry");
  }
  /// Validates the chosen kind's section (needs the model's embed_dims:
  /// ModelConfig::validate calls it).
  void check(const config::Key& k, int embed_dims) const {
    switch (kind) {
      case ViewTransformerKind::kGkt: gkt.check(k / "gkt", embed_dims); break;
      case ViewTransformerKind::kBevFormer: bevformer.check(k / "bevformer", embed_dims); break;
      case ViewTransformerKind::kLss: lss.check(k / "lss"); break;
    }
  }
};

/// The temporal-fusion baselines (paper Table V): the previous frame's BEV
/// fused into the current one by deformable self-attention or a GRU.
struct FusionConfig {
  TemporalFusionKind kind = TemporalFusionKind::kNone;
  int num_heads = 8;   ///< self-attention heads
  int num_points = 4;  ///< self-attention sampling points
  double dropout = 0.1;

  template <class V>
  void visit(V& v) {
    v("kind", kind, "BEV fusion baseline: none | self_attention | gru");
    v("num_heads", num_heads, "self_attention heads");
    v("num_points", num_points, "self_attention sampling points");
    v("dropout", dropout, "fusion dropout");
  }
  void check(const config::Key& k, int embed_dims) const {
    if (kind == TemporalFusionKind::kNone) return;
    config::require(embed_dims % num_heads == 0, k / "num_heads", "must divide embed_dims (",
                    embed_dims, "), got ", num_heads);
    config::require_min(k / "num_points", num_points, 1);
    config::require(dropout >= 0 && dropout < 1, k / "dropout", "expected [0, 1), got ", dropout);
  }
};

/// MapTR decoder.
struct DecoderConfig {
  int num_heads = 8;
  int num_points = 4;  ///< deformable cross-attention points per head
  int ffn_dims = 512;
  double dropout = 0.1;
  bool decoupled_self_attention = false;  ///< MapTRv2 inter-instance + intra-instance attention
  /// Self-attention in query / key tiles with an online softmax
  /// (ops::chunked_attention); false = the plain formula, which holds the
  /// [batch·heads, S, S] scores (1.57 GB per layer for 7000 joint queries).
  bool memory_efficient_attention = true;

  template <class V>
  void visit(V& v) {
    v("num_heads", num_heads, "attention heads");
    v("num_points", num_points, "deformable cross-attention points per head");
    v("ffn_dims", ffn_dims, "decoder FFN hidden width");
    v("dropout", dropout, "decoder dropout");
    v("decoupled_self_attention", decoupled_self_attention,
      "MapTRv2 decoupled instance / point self-attention");
    v("memory_efficient_attention", memory_efficient_attention,
      "tiled online-softmax self-attention (false = the plain [S, S] formula)");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "num_heads", num_heads, 1);
    config::require_min(k / "num_points", num_points, 1);
    config::require(dropout >= 0 && dropout < 1, k / "dropout", "expected [0, 1), got ", dropout);
  }
};

/// VPPSM: vector point pre-selection (decision 3).
struct VppsmConfig {
  bool enabled = true;            ///< off = MapTR's learned queries and reference points
  bool position_encoding = true;  ///< geometric PE M_g (the "PE" ablation row)
  bool weight_module = true;      ///< H_w: 1x1 conv over the instance maps before top-k
  PointOrder point_order = PointOrder::kPrincipalAxis;
  int trunk_width = 64;     ///< θ_p ResNet-18 stem width (stages: w, 2w, 4w)
  int head_channels = 128;  ///< hidden width of the instance / semantic heads

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "VPPSM on (off = MapTR learned queries)");
    v("position_encoding", position_encoding, "geometric position encoder M_g");
    v("weight_module", weight_module, "weight module H_w before top-k");
    v("point_order", point_order, "principal_axis | score");
    v("trunk_width", trunk_width, "coarse network stem width (stages w, 2w, 4w)");
    v("head_channels", head_channels, "instance / semantic head hidden width");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "trunk_width", trunk_width, 4);
    config::require(head_channels >= 1, k / "head_channels", "must be >= 1");
  }
};

/// GridMask on the camera images in training (models/grid_mask.h), as MapTR
/// and MapTRv2 train (use_grid_mask=True: prob 0.7, ratio 0.5, mode 1).
struct GridMaskConfig {
  bool enabled = false;
  double prob = 0.7;   ///< chance a forward is masked
  double ratio = 0.5;  ///< stripe width / period
  int mode = 1;        ///< 1: keep the stripes, zero the squares; 0: the inverse

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "GridMask the training images");
    v("prob", prob, "chance a training forward is masked");
    v("ratio", ratio, "kept stripe width as a fraction of the grid period");
    v("mode", mode, "1: keep the stripes (MapTR), 0: zero the stripes");
  }
  void validate(const config::Key& k) const {
    config::require(prob >= 0 && prob <= 1, k / "prob", "must be in [0, 1], got ", prob);
    config::require(ratio > 0 && ratio < 1, k / "ratio", "must be in (0, 1), got ", ratio);
    config::require(mode == 0 || mode == 1, k / "mode", "must be 0 or 1, got ", mode);
  }
};

/// One-to-many hybrid queries (decision 6), training only. K, the number of
/// ground-truth repeats of their matching, is a loss key (loss.one2many.repeats).
struct HybridConfig {
  int num_queries = 0;  ///< T extra instance queries (0 = off)

  template <class V>
  void visit(V& v) {
    v("num_queries", num_queries, "T one-to-many instance queries (0 = off)");
  }
  void validate(const config::Key& k) const {
    config::require_min(k / "num_queries", num_queries, 0);
  }
};

/// MapTRv2's auxiliary segmentation heads (maptrv2_head.py, `aux_seg`):
/// training-only outputs, built only when on, never run at inference.
struct AuxSegConfig {
  bool bev = false;  ///< BEV head on the BEV features (MapTRv2 `bev_seg`)
  bool pv = false;   ///< perspective head on the last FPN level (MapTRv2 `pv_seg`)
  /// Output channels (MapTRv2 `seg_classes`): 1 = any map element, or one
  /// per data class (checked against data.classes in train/method_rules).
  int classes = 1;

  template <class V>
  void visit(V& v) {
    v("bev", bev, "BEV segmentation head (training only)");
    v("pv", pv, "perspective segmentation head on the last FPN level (training only)");
    v("classes", classes, "segmentation channels: 1 (any element) or one per data class");
  }
  void validate(const config::Key& k) const { config::require_min(k / "classes", classes, 1); }
};

struct ModelConfig {
  int embed_dims = 256;
  int num_queries = 50;          ///< one-to-one instance queries
  int num_points_per_line = 20;  ///< point queries per instance
  int num_decoder_layers = 6;
  int contrastive_dims = 256;  ///< AIFCL embedding head width (0 = no head)
  FusionConfig fusion;
  BackboneConfig backbone;
  int fpn_out_levels = 1;  ///< FPN outputs (extra levels by stride-2 max-pool)
  ViewTransformerConfig view_transformer;
  DecoderConfig decoder;
  VppsmConfig vppsm;
  HybridConfig hybrid;
  GridMaskConfig grid_mask;
  AuxSegConfig aux_seg;

  template <class V>
  void visit(V& v) {
    v("embed_dims", embed_dims, "channels of BEV and queries");
    v("num_queries", num_queries, "instance queries");
    v("num_points_per_line", num_points_per_line, "point queries per instance");
    v("num_decoder_layers", num_decoder_layers, "decoder layers");
    v("contrastive_dims", contrastive_dims, "contrastive embedding dims (0 = no head)");
    v("fusion", fusion, "temporal-fusion baseline of the BEV");
    v.moved("temporal_fusion", "fusion.kind");
    v("backbone", backbone, "image backbone");
    v("fpn_out_levels", fpn_out_levels, "FPN output levels");
    v("view_transformer", view_transformer, "BEV encoder");
    v("decoder", decoder, "map decoder");
    v("vppsm", vppsm, "vector point pre-selection");
    v("hybrid", hybrid, "one-to-many hybrid queries");
    v("grid_mask", grid_mask, "GridMask augmentation of the training images");
    v("aux_seg", aux_seg, "MapTRv2 auxiliary BEV / perspective segmentation heads");
  }
  void validate(const config::Key& k) const {
    config::require(embed_dims > 0 && embed_dims % 8 == 0, k / "embed_dims",
                    "must be a positive multiple of 8, got ", embed_dims);
    config::require_above(k / "num_queries", num_queries, 0);
    config::require_min(k / "num_points_per_line", num_points_per_line, 2);
    config::require_min(k / "num_decoder_layers", num_decoder_layers, 1);
    config::require_min(k / "contrastive_dims", contrastive_dims, 0);
    config::require(fpn_out_levels >= static_cast<int>(backbone.out_indices.size()),
                    k / "fpn_out_levels", "must be >= the number of backbone out_indices (",
                    backbone.out_indices.size(), "), got ", fpn_out_levels);
    config::require(embed_dims % decoder.num_heads == 0, k / "decoder" / "num_heads",
                    "must divide embed_dims (", embed_dims, "), got ", decoder.num_heads);
    view_transformer.check(k / "view_transformer", embed_dims);
    fusion.check(k / "fusion", embed_dims);
    if (view_transformer.kind == ViewTransformerKind::kGkt ||
        view_transformer.kind == ViewTransformerKind::kLss) {
      config::require(fpn_out_levels == 1, k / "fpn_out_levels",
                      "gkt and lss use one feature level, got ", fpn_out_levels);
    }
  }
};

}  // namespace dtcl::models
