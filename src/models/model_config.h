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
                 {ViewTransformerKind::kBevFormer, "bevformer"},
                 {ViewTransformerKind::kLss, "lss"})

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
  int depth = 50;           ///< 18 | 34 | 50
  int base_width = 64;      ///< stem / layer1 width (64 = torchvision; smaller for tiny models)
  /// torchvision `.pth` state dict loaded when training starts (not on
  /// resume); "" or "none" = random init (models/pretrained.h).
  std::string pretrained;
  int frozen_stages = 1;    ///< -1 none, 0 stem, k stem + layer1..k
  bool norm_eval = true;    ///< BatchNorm always uses running stats, affine frozen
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
    config::require(base_width >= 4, k / "base_width", "must be >= 4, got ", base_width);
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

/// BEV encoder: GKT / BEVFormer spatial cross-attention, or LSS.
struct ViewTransformerConfig {
  ViewTransformerKind kind = ViewTransformerKind::kGkt;
  int num_layers = 1;              ///< encoder layers (gkt / bevformer)
  int num_points_in_pillar = 4;    ///< z anchors per BEV cell
  std::vector<double> z_range{-2.0, 2.0};  ///< pillar anchor z range, metres
  int ffn_dims = 512;              ///< FFN hidden width
  double dropout = 0.1;
  bool use_can_bus = true;         ///< add can_bus MLP to the BEV queries
  std::vector<int> gkt_kernel{3, 5};  ///< GKT taps (rows, cols)
  int tsa_heads = 8;               ///< temporal self-attention heads
  int tsa_points = 4;              ///< temporal self-attention points
  int deform_heads = 8;            ///< bevformer spatial cross-attention heads
  int deform_points = 8;           ///< bevformer sampling points per query (split over anchors)
  /// LSS: depth bins [min, max, step] metres, pooling z range, BEV upsampling factor.
  std::vector<double> dbound{1.0, 35.0, 0.5};
  std::vector<double> lss_z_range{-10.0, 10.0};
  int lss_downsample = 2;
  int lss_aspp_mid = 96;
  bool lss_voxel_trunc = false;  ///< MapTRv2's voxel index: truncate toward zero (not floor)
  LssGeometry lss_geometry = LssGeometry::kModelFrame;  ///< frustum + DepthNet camera inputs

  template <class V>
  void visit(V& v) {
    v("kind", kind, "gkt | bevformer | lss");
    v("num_layers", num_layers, "encoder layers (gkt / bevformer)");
    v("num_points_in_pillar", num_points_in_pillar, "z anchors per BEV cell");
    v("z_range", z_range, "[zmin, zmax] of the pillar anchors, metres");
    v("ffn_dims", ffn_dims, "encoder FFN hidden width");
    v("dropout", dropout, "encoder dropout");
    v("use_can_bus", use_can_bus, "add the can_bus MLP to the BEV queries");
    v("gkt_kernel", gkt_kernel, "GKT kernel [rows, cols]");
    v("tsa_heads", tsa_heads, "temporal self-attention heads");
    v("tsa_points", tsa_points, "temporal self-attention sampling points");
    v("deform_heads", deform_heads, "bevformer cross-attention heads");
    v("deform_points", deform_points, "bevformer cross-attention points per query");
    v("dbound", dbound, "LSS depth bins [min, max, step] metres");
    v("lss_z_range", lss_z_range, "LSS pooling [zmin, zmax] metres");
    v("lss_downsample", lss_downsample, "LSS pooling grid = BEV x this, then strided conv");
    v("lss_aspp_mid", lss_aspp_mid, "LSS DepthNet ASPP mid channels");
    v("lss_voxel_trunc", lss_voxel_trunc,
      "LSS voxel index truncates toward zero like MapTRv2's .long() (false = floor)");
    v("lss_geometry", lss_geometry,
      "LSS camera geometry: model_frame (cam2model with ego motion) | maptrv2 (static "
      "cam2ego, ego->lidar, original intrinsics)");
  }
  void validate(const config::Key& k) const {
    config::require(num_layers >= 1, k / "num_layers", "must be >= 1, got ", num_layers);
    config::require(num_points_in_pillar >= 1, k / "num_points_in_pillar",
                    "must be >= 1, got ", num_points_in_pillar);
    config::require(z_range.size() == 2 && z_range[0] < z_range[1], k / "z_range",
                    "expected [zmin, zmax] with zmin < zmax");
    config::require(gkt_kernel.size() == 2 && gkt_kernel[0] >= 1 && gkt_kernel[1] >= 1,
                    k / "gkt_kernel", "expected [rows, cols] >= 1");
    config::require(deform_points % num_points_in_pillar == 0, k / "deform_points",
                    "must be a multiple of num_points_in_pillar (", num_points_in_pillar,
                    "), got ", deform_points);
    config::require(dbound.size() == 3 && dbound[0] > 0 && dbound[1] > dbound[0] &&
                        dbound[2] > 0, k / "dbound", "expected [min > 0, max > min, step > 0]");
    config::require(lss_z_range.size() == 2 && lss_z_range[0] < lss_z_range[1],
                    k / "lss_z_range", "expected [zmin, zmax] with zmin < zmax");
    config::require(lss_downsample == 1 || lss_downsample == 2, k / "lss_downsample",
                    "expected 1 or 2, got ", lss_downsample);
    config::require(dropout >= 0 && dropout < 1, k / "dropout", "expected [0, 1), got ", dropout);
  }
};

/// MapTR decoder.
struct DecoderConfig {
  int num_heads = 8;
  int num_points = 4;        ///< deformable cross-attention points per head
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
    config::require(num_heads >= 1, k / "num_heads", "must be >= 1, got ", num_heads);
    config::require(num_points >= 1, k / "num_points", "must be >= 1, got ", num_points);
    config::require(dropout >= 0 && dropout < 1, k / "dropout", "expected [0, 1), got ", dropout);
  }
};

/// VPPSM: vector point pre-selection (decision 3).
struct VppsmConfig {
  bool enabled = true;              ///< off = MapTR's learned queries and reference points
  bool position_encoding = true;    ///< geometric PE M_g (the "PE" ablation row)
  bool weight_module = true;        ///< H_w: 1x1 conv over the instance maps before top-k
  PointOrder point_order = PointOrder::kPrincipalAxis;
  int trunk_width = 64;             ///< θ_p ResNet-18 stem width (stages: w, 2w, 4w)
  int head_channels = 128;          ///< hidden width of the instance / semantic heads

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
    config::require(trunk_width >= 4, k / "trunk_width", "must be >= 4, got ", trunk_width);
    config::require(head_channels >= 1, k / "head_channels", "must be >= 1");
  }
};

/// One-to-many hybrid queries (decision 6), training only. K, the number of
/// ground-truth repeats of their matching, is a loss key (loss.one2many.repeats).
struct HybridConfig {
  int num_queries = 0;   ///< T extra instance queries (0 = off)

  template <class V>
  void visit(V& v) {
    v("num_queries", num_queries, "T one-to-many instance queries (0 = off)");
  }
  void validate(const config::Key& k) const {
    config::require(num_queries >= 0, k / "num_queries", "must be >= 0, got ", num_queries);
  }
};

struct ModelConfig {
  int embed_dims = 256;
  int num_queries = 50;          ///< one-to-one instance queries
  int num_points_per_line = 20;  ///< point queries per instance
  int num_decoder_layers = 6;
  int contrastive_dims = 256;    ///< AIFCL embedding head width (0 = no head)
  TemporalFusionKind temporal_fusion = TemporalFusionKind::kNone;
  BackboneConfig backbone;
  int fpn_out_levels = 1;        ///< FPN outputs (extra levels by stride-2 max-pool)
  ViewTransformerConfig view_transformer;
  DecoderConfig decoder;
  VppsmConfig vppsm;
  HybridConfig hybrid;

  template <class V>
  void visit(V& v) {
    v("embed_dims", embed_dims, "channels of BEV and queries");
    v("num_queries", num_queries, "instance queries");
    v("num_points_per_line", num_points_per_line, "point queries per instance");
    v("num_decoder_layers", num_decoder_layers, "decoder layers");
    v("contrastive_dims", contrastive_dims, "contrastive embedding dims (0 = no head)");
    v("temporal_fusion", temporal_fusion, "BEV fusion baseline: none | self_attention | gru");
    v("backbone", backbone, "image backbone");
    v("fpn_out_levels", fpn_out_levels, "FPN output levels");
    v("view_transformer", view_transformer, "BEV encoder");
    v("decoder", decoder, "map decoder");
    v("vppsm", vppsm, "vector point pre-selection");
    v("hybrid", hybrid, "one-to-many hybrid queries");
  }
  void validate(const config::Key& k) const {
    config::require(embed_dims > 0 && embed_dims % 8 == 0, k / "embed_dims",
                    "must be a positive multiple of 8, got ", embed_dims);
    config::require(num_queries > 0, k / "num_queries", "must be > 0, got ", num_queries);
    config::require(num_points_per_line >= 2, k / "num_points_per_line",
                    "must be >= 2, got ", num_points_per_line);
    config::require(num_decoder_layers >= 1, k / "num_decoder_layers",
                    "must be >= 1, got ", num_decoder_layers);
    config::require(contrastive_dims >= 0, k / "contrastive_dims", "must be >= 0, got ",
                    contrastive_dims);
    config::require(fpn_out_levels >= static_cast<int>(backbone.out_indices.size()),
                    k / "fpn_out_levels", "must be >= the number of backbone out_indices (",
                    backbone.out_indices.size(), "), got ", fpn_out_levels);
    config::require(embed_dims % decoder.num_heads == 0, k / "decoder" / "num_heads",
                    "must divide embed_dims (", embed_dims, "), got ", decoder.num_heads);
    config::require(embed_dims % view_transformer.tsa_heads == 0,
                    k / "view_transformer" / "tsa_heads", "must divide embed_dims (",
                    embed_dims, "), got ", view_transformer.tsa_heads);
    config::require(embed_dims % view_transformer.deform_heads == 0,
                    k / "view_transformer" / "deform_heads", "must divide embed_dims (",
                    embed_dims, "), got ", view_transformer.deform_heads);
    config::require(embed_dims % view_transformer.num_points_in_pillar == 0,
                    k / "view_transformer" / "num_points_in_pillar",
                    "must divide embed_dims (GKT: one anchor per head), got ",
                    view_transformer.num_points_in_pillar);
    if (view_transformer.kind == ViewTransformerKind::kGkt ||
        view_transformer.kind == ViewTransformerKind::kLss) {
      config::require(fpn_out_levels == 1, k / "fpn_out_levels",
                      "gkt and lss use one feature level, got ", fpn_out_levels);
    }
  }
};

}  // namespace dtcl::models
