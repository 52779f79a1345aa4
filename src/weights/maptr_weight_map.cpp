#include "weights/maptr_weight_map.h"

#include <c10/util/Exception.h>

#include <cctype>

#include "core/error.h"

namespace dtcl::weights {
namespace {

using T = WeightTransform;

// Placeholders (see the header): {n} = a decimal index, {*} = the rest.
//
// MapTR-tiny R50 GKT (hustvl/MapTR main, projects/configs/maptr/
// maptr_tiny_r50_24e.py). Module names on the MapTR side come from
//   mmdet ResNet / FPN (img_backbone, img_neck: ConvModule wraps `.conv`),
//   maptr/dense_heads/maptr_head.py (MapTRHead: bev_embedding,
//     positional_encoding, instance_embedding, pts_embedding, cls_branches,
//     reg_branches, code_weights),
//   maptr/modules/transformer.py (MapTRPerceptionTransformer: level_embeds,
//     cams_embeds, reference_points, can_bus_mlp with its `norm`),
//   bevformer/modules/encoder.py (BEVFormerLayer, mmcv BaseTransformerLayer:
//     attentions / ffns / norms in operation order),
//   maptr/modules/geometry_kernel_attention.py (GeometrySptialCrossAttention
//     → output_proj, .attention = GeometryKernelAttention → attention_weights,
//     value_proj; no output_proj of its own),
//   mmcv 1.x MultiheadAttention (.attn = torch.nn.MultiheadAttention, fused
//     in_proj_weight [3C, C] — the layout of torch::nn::MultiheadAttention) and
//   FFN (layers.0.0 = first Linear, layers.1 = second Linear).
const std::vector<WeightRule> kMapTR = {
    // ResNet-50: mmdet and torchvision (ours) share every name.
    {"img_backbone.{*}", "backbone.{*}", T::kCopy, "mmdet ResNet = torchvision layout"},
    {"img_neck.lateral_convs.{n}.conv.{*}", "neck.lateral_convs.{n}.{*}", T::kCopy,
     "mmdet FPN ConvModule(.conv), no norm"},
    {"img_neck.fpn_convs.{n}.conv.{*}", "neck.fpn_convs.{n}.{*}", T::kCopy,
     "mmdet FPN ConvModule(.conv), no norm"},
    // Head-level tensors of MapTRHead.
    {"pts_bbox_head.bev_embedding.weight", "encoder.bev_embedding.weight", T::kCopy,
     "maptr_head.py: BEV queries [bev_h*bev_w, C], row-major from ymin"},
    {"pts_bbox_head.positional_encoding.{*}", "encoder.positional_encoding.{*}", T::kCopy,
     "mmdet LearnedPositionalEncoding row_embed / col_embed"},
    {"pts_bbox_head.instance_embedding.weight", "instance_embedding.weight", T::kCopy,
     "maptr_head.py query_embed_type='instance_pts' [num_vec, 2C]"},
    {"pts_bbox_head.pts_embedding.weight", "pts_embedding.weight", T::kCopy,
     "maptr_head.py [num_pts_per_vec, 2C]"},
    {"pts_bbox_head.cls_branches.{n}.{*}", "decoder.cls_branches.{n}.seq.{*}", T::kCopy,
     "Linear-LN-ReLU x2, Linear: indices 0 1 3 4 6 on both sides"},
    {"pts_bbox_head.reg_branches.{n}.{*}", "decoder.reg_branches.{n}.seq.{*}", T::kCopy,
     "Linear-ReLU x2, Linear(C, 2): indices 0 2 4 on both sides"},
    {"pts_bbox_head.code_weights", "", T::kDrop,
     "box-loss weights (a frozen Parameter), training only"},
    // MapTRPerceptionTransformer.
    {"pts_bbox_head.transformer.level_embeds", "encoder.level_embeds", T::kLeadingRows,
     "transformer.py allocates num_feature_levels=4 rows; level l uses row l"},
    {"pts_bbox_head.transformer.cams_embeds", "encoder.cams_embeds", T::kCopy,
     "transformer.py [num_cams, C]"},
    {"pts_bbox_head.transformer.reference_points.{*}", "reference_points.{*}", T::kCopy,
     "transformer.py Linear(C, 2) on query_pos"},
    {"pts_bbox_head.transformer.can_bus_mlp.0.{*}", "encoder.can_bus_mlp.seq.0.{*}", T::kCopy,
     "Linear(18, C/2)"},
    {"pts_bbox_head.transformer.can_bus_mlp.2.{*}", "encoder.can_bus_mlp.seq.2.{*}", T::kCopy,
     "Linear(C/2, C)"},
    {"pts_bbox_head.transformer.can_bus_mlp.norm.{*}", "encoder.can_bus_norm.{*}", T::kCopy,
     "can_bus_norm=True appends LayerNorm(C) named 'norm'"},
    // BEVFormer encoder layers: (self_attn, norm, cross_attn, norm, ffn, norm).
    {"pts_bbox_head.transformer.encoder.layers.{n}.attentions.0.{*}",
     "encoder.layers.{n}.self_attn.{*}", T::kCopy,
     "TemporalSelfAttention: sampling_offsets, attention_weights, value_proj, output_proj"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.attentions.1.output_proj.{*}",
     "encoder.layers.{n}.cross_attn.output_proj.{*}", T::kCopy,
     "GeometrySptialCrossAttention.output_proj"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.attentions.1.attention.attention_weights.{*}",
     "encoder.layers.{n}.cross_attn.attention_weights.{*}", T::kGktTapOrder,
     "GeometryKernelAttention rows (head, level, tap); tap = kx*kh + ky there, ky*kw + kx here"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.attentions.1.attention.value_proj.{*}",
     "encoder.layers.{n}.cross_attn.value_proj.{*}", T::kCopy,
     "GeometryKernelAttention.value_proj"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.ffns.0.layers.0.0.{*}",
     "encoder.layers.{n}.ffn.fc1.{*}", T::kCopy, "mmcv FFN first Linear"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.ffns.0.layers.1.{*}",
     "encoder.layers.{n}.ffn.fc2.{*}", T::kCopy, "mmcv FFN second Linear"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.norms.0.{*}", "encoder.layers.{n}.norm1.{*}",
     T::kCopy, "after self_attn"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.norms.1.{*}", "encoder.layers.{n}.norm2.{*}",
     T::kCopy, "after cross_attn"},
    {"pts_bbox_head.transformer.encoder.layers.{n}.norms.2.{*}", "encoder.layers.{n}.norm3.{*}",
     T::kCopy, "after ffn"},
    // MapTR decoder layers (DetrTransformerDecoderLayer):
    // (self_attn, norm, cross_attn, norm, ffn, norm).
    {"pts_bbox_head.transformer.decoder.layers.{n}.attentions.0.attn.{*}",
     "decoder.layers.{n}.self_attn.{*}", T::kCopy,
     "mmcv MultiheadAttention → torch MultiheadAttention (in_proj_weight fused q/k/v)"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.attentions.1.{*}",
     "decoder.layers.{n}.cross_attn.{*}", T::kCopy,
     "CustomMSDeformableAttention: sampling_offsets, attention_weights, value_proj, output_proj"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.ffns.0.layers.0.0.{*}",
     "decoder.layers.{n}.ffn.fc1.{*}", T::kCopy, "mmcv FFN first Linear"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.ffns.0.layers.1.{*}",
     "decoder.layers.{n}.ffn.fc2.{*}", T::kCopy, "mmcv FFN second Linear"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.norms.0.{*}", "decoder.layers.{n}.norm1.{*}",
     T::kCopy, "after self_attn"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.norms.1.{*}", "decoder.layers.{n}.norm2.{*}",
     T::kCopy, "after cross_attn"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.norms.2.{*}", "decoder.layers.{n}.norm3.{*}",
     T::kCopy, "after ffn"},
};

// MapTRv2 R50 nuScenes (hustvl/MapTR maptrv2, projects/configs/maptrv2/
// maptrv2_nusc_r50_24ep.py): the same backbone, neck and head names, a
// decoder of DecoupledDetrTransformerDecoderLayer (self_attn = inter-instance,
// norm, self_attn = intra-instance, norm, cross_attn, norm, ffn, norm) and
// 50 + 300 instance queries (one-to-one then one-to-many). Its encoder is
// MapTRv2's LSSTransform (BEVDepth DepthNet), mapped onto models/lss.h.
const std::vector<WeightRule> kMapTRv2 = {
    {"img_backbone.{*}", "backbone.{*}", T::kCopy, "mmdet ResNet = torchvision layout"},
    {"img_neck.lateral_convs.{n}.conv.{*}", "neck.lateral_convs.{n}.{*}", T::kCopy,
     "mmdet FPN ConvModule(.conv)"},
    {"img_neck.fpn_convs.{n}.conv.{*}", "neck.fpn_convs.{n}.{*}", T::kCopy,
     "mmdet FPN ConvModule(.conv)"},
    {"pts_bbox_head.instance_embedding.weight", "instance_embedding.weight", T::kCopy,
     "maptrv2_head.py [num_vec_one2one + num_vec_one2many, 2C]"},
    {"pts_bbox_head.pts_embedding.weight", "pts_embedding.weight", T::kCopy,
     "maptrv2_head.py [num_pts_per_vec, 2C]"},
    {"pts_bbox_head.cls_branches.{n}.{*}", "decoder.cls_branches.{n}.seq.{*}", T::kCopy,
     "as MapTR"},
    {"pts_bbox_head.reg_branches.{n}.{*}", "decoder.reg_branches.{n}.seq.{*}", T::kCopy,
     "as MapTR"},
    {"pts_bbox_head.code_weights", "", T::kDrop, "box-loss weights, training only"},
    // maptrv2_head.py aux_seg heads: Sequential(Conv3x3 no bias, ReLU,
    // Conv1x1) = models/seg_head.h conv1 / conv2; built only with
    // model.aux_seg, so a config without them drops them.
    {"pts_bbox_head.seg_head.0.{*}", "seg_head.conv1.{*}", T::kCopyIfBuilt,
     "BEV segmentation head 3x3 conv (training only)"},
    {"pts_bbox_head.seg_head.2.{*}", "seg_head.conv2.{*}", T::kCopyIfBuilt,
     "BEV segmentation head 1x1 conv (training only)"},
    {"pts_bbox_head.pv_seg_head.0.{*}", "pv_seg_head.conv1.{*}", T::kCopyIfBuilt,
     "perspective segmentation head 3x3 conv (training only)"},
    {"pts_bbox_head.pv_seg_head.2.{*}", "pv_seg_head.conv2.{*}", T::kCopyIfBuilt,
     "perspective segmentation head 1x1 conv (training only)"},
    // mmcv saves the buffers of the head's loss modules: SimpleLoss wraps
    // nn.BCEWithLogitsLoss, whose pos_weight buffer lands in the state dict
    // (loss_seg.loss_fn.pos_weight, loss_pv_seg.loss_fn.pos_weight); the
    // values are the config's loss.seg / loss.pv_seg pos_weight.
    {"pts_bbox_head.loss_{*}", "", T::kDrop, "loss-module buffers (BCE pos_weight), training only"},
    {"pts_bbox_head.bev_embedding.weight", "", T::kDrop,
     "BEV queries: allocated by the head, unused by the LSS encoder"},
    {"pts_bbox_head.positional_encoding.{*}", "", T::kDrop,
     "BEV positional encoding: unused by the LSS encoder"},
    {"pts_bbox_head.transformer.level_embeds", "", T::kDrop, "unused by the LSS encoder"},
    {"pts_bbox_head.transformer.cams_embeds", "", T::kDrop, "unused by the LSS encoder"},
    {"pts_bbox_head.transformer.can_bus_mlp.{*}", "", T::kDrop, "unused by the LSS encoder"},
    {"pts_bbox_head.transformer.reference_points.{*}", "reference_points.{*}", T::kCopy,
     "transformer.py Linear(C, 2) on query_pos"},
    // LSSTransform (maptr/modules/encoder.py): BEVDepth's DepthNet and a
    // 3-conv downsample block; dx / bx / nx are grid constants saved as
    // frozen Parameters, recomputed from the config here.
    {"pts_bbox_head.transformer.encoder.dx", "", T::kDrop, "LSS grid step (frozen Parameter)"},
    {"pts_bbox_head.transformer.encoder.bx", "", T::kDrop, "LSS grid origin (frozen Parameter)"},
    {"pts_bbox_head.transformer.encoder.nx", "", T::kDrop, "LSS grid size (frozen Parameter)"},
    {"pts_bbox_head.transformer.encoder.depth_net.reduce_conv.0.weight",
     "lss.depthnet.reduce.0.weight", T::kCopy, "reduce_conv 3x3 conv"},
    {"pts_bbox_head.transformer.encoder.depth_net.reduce_conv.0.bias",
     "lss.depthnet.reduce.1.running_mean", T::kConvBiasIntoBn,
     "reduce_conv's conv has a bias, ours none: BN(x + b) = BN with running_mean - b"},
    {"pts_bbox_head.transformer.encoder.depth_net.reduce_conv.1.{*}", "lss.depthnet.reduce.1.{*}",
     T::kCopy, "reduce_conv BatchNorm2d"},
    {"pts_bbox_head.transformer.encoder.depth_net.bn.num_batches_tracked",
     "lss.depthnet.cam_bn.num_batches_tracked", T::kCopy, "camera-vector BatchNorm1d(22)"},
    {"pts_bbox_head.transformer.encoder.depth_net.bn.{*}", "lss.depthnet.cam_bn.{*}",
     T::kLssCameraColumns, "get_mlp_input order (.., a00, a01, t0, a10, a11, t1, ..)"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_mlp.fc1.weight",
     "lss.depthnet.depth_mlp.0.weight", T::kLssCameraColumns, "Mlp(22, C, C).fc1 columns"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_mlp.fc1.bias",
     "lss.depthnet.depth_mlp.0.bias", T::kCopy, "Mlp.fc1"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_mlp.fc2.{*}",
     "lss.depthnet.depth_mlp.2.{*}", T::kCopy, "Mlp.fc2"},
    {"pts_bbox_head.transformer.encoder.depth_net.context_mlp.fc1.weight",
     "lss.depthnet.context_mlp.0.weight", T::kLssCameraColumns, "Mlp(22, C, C).fc1 columns"},
    {"pts_bbox_head.transformer.encoder.depth_net.context_mlp.fc1.bias",
     "lss.depthnet.context_mlp.0.bias", T::kCopy, "Mlp.fc1"},
    {"pts_bbox_head.transformer.encoder.depth_net.context_mlp.fc2.{*}",
     "lss.depthnet.context_mlp.2.{*}", T::kCopy, "Mlp.fc2"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_se.conv_reduce.{*}",
     "lss.depthnet.depth_se.0.{*}", T::kCopy, "SELayer.conv_reduce"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_se.conv_expand.{*}",
     "lss.depthnet.depth_se.2.{*}", T::kCopy, "SELayer.conv_expand"},
    {"pts_bbox_head.transformer.encoder.depth_net.context_se.conv_reduce.{*}",
     "lss.depthnet.context_se.0.{*}", T::kCopy, "SELayer.conv_reduce"},
    {"pts_bbox_head.transformer.encoder.depth_net.context_se.conv_expand.{*}",
     "lss.depthnet.context_se.2.{*}", T::kCopy, "SELayer.conv_expand"},
    {"pts_bbox_head.transformer.encoder.depth_net.context_conv.{*}",
     "lss.depthnet.context_conv.{*}", T::kCopy, "1x1 context conv"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp1.atrous_conv.{*}",
     "lss.depthnet.aspp.branches.0.0.{*}", T::kCopy, "BEVDepth ASPP, dilation 1"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp1.bn.{*}",
     "lss.depthnet.aspp.branches.0.1.{*}", T::kCopy, ""},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp2.atrous_conv.{*}",
     "lss.depthnet.aspp.branches.1.0.{*}", T::kCopy, "dilation 6"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp2.bn.{*}",
     "lss.depthnet.aspp.branches.1.1.{*}", T::kCopy, ""},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp3.atrous_conv.{*}",
     "lss.depthnet.aspp.branches.2.0.{*}", T::kCopy, "dilation 12"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp3.bn.{*}",
     "lss.depthnet.aspp.branches.2.1.{*}", T::kCopy, ""},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp4.atrous_conv.{*}",
     "lss.depthnet.aspp.branches.3.0.{*}", T::kCopy, "dilation 18"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.aspp4.bn.{*}",
     "lss.depthnet.aspp.branches.3.1.{*}", T::kCopy, ""},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.global_avg_pool.{*}",
     "lss.depthnet.aspp.pool.{*}", T::kCopy, "image-pool branch (1 = conv, 2 = BN)"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.conv1.{*}",
     "lss.depthnet.aspp.project.0.{*}", T::kCopy, "ASPP projection conv"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.3.bn1.{*}",
     "lss.depthnet.aspp.project.1.{*}", T::kCopy, "ASPP projection BN"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.{n}.conv{*}",
     "lss.depthnet.depth_blocks.{n}.conv{*}", T::kCopy,
     "depth_conv[0..2] = mmdet BasicBlock (after the ASPP rules: 3 is the ASPP)"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.{n}.bn{*}",
     "lss.depthnet.depth_blocks.{n}.bn{*}", T::kCopy, "depth_conv[0..2] = mmdet BasicBlock"},
    {"pts_bbox_head.transformer.encoder.depth_net.depth_conv.4.{*}", "lss.depthnet.depth_conv.{*}",
     T::kCopy, "final 1x1 conv to the depth bins (use_dcn=False)"},
    {"pts_bbox_head.transformer.encoder.downsample.{*}", "lss.downsample.{*}", T::kCopy,
     "(conv, BN, ReLU) x 3, stride 2 in the middle: indices 0 1 3 4 6 7 on both sides"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.attentions.0.attn.{*}",
     "decoder.layers.{n}.self_attn.{*}", T::kCopy, "inter-instance MultiheadAttention"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.attentions.1.attn.{*}",
     "decoder.layers.{n}.point_attn.{*}", T::kCopy, "intra-instance MultiheadAttention"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.attentions.2.{*}",
     "decoder.layers.{n}.cross_attn.{*}", T::kCopy, "CustomMSDeformableAttention"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.ffns.0.layers.0.0.{*}",
     "decoder.layers.{n}.ffn.fc1.{*}", T::kCopy, "mmcv FFN first Linear"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.ffns.0.layers.1.{*}",
     "decoder.layers.{n}.ffn.fc2.{*}", T::kCopy, "mmcv FFN second Linear"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.norms.0.{*}", "decoder.layers.{n}.norm1.{*}",
     T::kCopy, "after the inter-instance attention"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.norms.1.{*}",
     "decoder.layers.{n}.norm_point.{*}", T::kCopy, "after the intra-instance attention"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.norms.2.{*}", "decoder.layers.{n}.norm2.{*}",
     T::kCopy, "after cross_attn"},
    {"pts_bbox_head.transformer.decoder.layers.{n}.norms.3.{*}", "decoder.layers.{n}.norm3.{*}",
     T::kCopy, "after ffn"},
};

/// A pattern split into literal text and placeholders.
struct Piece {
  std::string literal;  ///< text before the placeholder
  char hole = 0;        ///< 'n', '*' or 0 (end)
};

std::vector<Piece> split_pattern(const std::string& p) {
  std::vector<Piece> out;
  std::string lit;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i] == '{' && i + 2 < p.size() && p[i + 2] == '}' &&
        (p[i + 1] == 'n' || p[i + 1] == '*')) {
      out.push_back({lit, p[i + 1]});
      lit.clear();
      i += 2;
    } else {
      lit += p[i];
    }
  }
  out.push_back({lit, 0});
  return out;
}

/// Matches `key` against `pattern`, filling `holes` with the captured text.
bool match_pattern(const std::string& pattern, const std::string& key,
                   std::vector<std::string>& holes) {
  holes.clear();
  size_t pos = 0;
  const auto pieces = split_pattern(pattern);
  for (const Piece& pc : pieces) {
    if (key.compare(pos, pc.literal.size(), pc.literal) != 0) return false;
    pos += pc.literal.size();
    if (pc.hole == 'n') {
      const size_t start = pos;
      while (pos < key.size() && std::isdigit(static_cast<unsigned char>(key[pos]))) ++pos;
      if (pos == start) return false;
      holes.push_back(key.substr(start, pos - start));
    } else if (pc.hole == '*') {
      if (pos >= key.size()) return false;
      holes.push_back(key.substr(pos));
      pos = key.size();
    }
  }
  return pos == key.size();
}

std::string fill_pattern(const std::string& pattern, const std::vector<std::string>& holes) {
  std::string out;
  size_t h = 0;
  for (const Piece& pc : split_pattern(pattern)) {
    out += pc.literal;
    if (pc.hole != 0) {
      TORCH_INTERNAL_ASSERT(h < holes.size(), "weight rule ", pattern, " has more holes");
      out += holes[h++];
    }
  }
  return out;
}

}  // namespace

SourceFormat parse_source_format(const std::string& name) {
  if (name == "maptr") return SourceFormat::kMapTR;
  if (name == "maptrv2") return SourceFormat::kMapTRv2;
  DTCL_FAIL(ErrorKind::kUsage, "--from", "expected maptr or maptrv2, got '", name, "'");
}

const char* source_format_name(SourceFormat f) {
  return f == SourceFormat::kMapTR ? "maptr" : "maptrv2";
}

const std::vector<WeightRule>& weight_rules(SourceFormat f) {
  return f == SourceFormat::kMapTR ? kMapTR : kMapTRv2;
}

std::optional<std::string> match_weight_rule(const WeightRule& rule,
                                             const std::string& source_key) {
  std::vector<std::string> holes;
  if (!match_pattern(rule.source, source_key, holes)) return std::nullopt;
  if (rule.transform == WeightTransform::kDrop) return std::string();
  return fill_pattern(rule.target, holes);
}

std::optional<std::string> invert_weight_rule(const WeightRule& rule,
                                              const std::string& target_key) {
  // A folded bias adjusts a target another rule fills; it is not its source.
  if (rule.transform == WeightTransform::kDrop ||
      rule.transform == WeightTransform::kConvBiasIntoBn) {
    return std::nullopt;
  }
  std::vector<std::string> holes;
  if (!match_pattern(rule.target, target_key, holes)) return std::nullopt;
  return fill_pattern(rule.source, holes);
}

}  // namespace dtcl::weights
