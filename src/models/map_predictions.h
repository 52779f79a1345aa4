// MapPredictions: everything a DTCLMapper forward returns, typed. L = decoder
// layers, B = batch, Q = one-to-one queries, T = one-to-many queries, P =
// points per instance, C = classes, D = contrastive embedding dims.
// Points are normalised to [0, 1] over the model-frame range
// (u = (x - xmin) / (xmax - xmin), v = (y - ymin) / (ymax - ymin)).
#pragma once

#include <ATen/Tensor.h>

namespace dtcl::models {

struct MapPredictions {
  /// float32 [L, B, Q, C] classification logits of every decoder layer.
  at::Tensor cls_logits;
  /// float32 [L, B, Q, P, 2] normalised points of every decoder layer.
  at::Tensor points;
  /// float32 [B, Q, D] AIFCL contrastive embeddings (last layer); undefined
  /// when the contrastive head is off.
  at::Tensor embeddings;
  /// One-to-many branch (training only; undefined otherwise):
  /// float32 [L, B, T, C] and [L, B, T, P, 2].
  at::Tensor o2m_cls_logits;
  at::Tensor o2m_points;
  /// VPPSM coarse instance maps Map_inst, float32 [B, Q, H_bev, W_bev]
  /// (logits); undefined when VPPSM is off.
  at::Tensor instance_maps;
  /// The maps VPPSM's top-k reads: H_w(Map_inst) [B, Q, H_bev, W_bev] with
  /// the weight module on, undefined without it.
  at::Tensor weighted_instance_maps;
  /// One-to-many instance maps [B, T, H_bev, W_bev] and their H_w output
  /// (training with hybrid queries only; undefined otherwise).
  at::Tensor o2m_instance_maps;
  at::Tensor o2m_weighted_instance_maps;
  /// VPPSM semantic logits, float32 [B, C + 1, H_bev, W_bev] (0 = background).
  at::Tensor semantic_logits;
  /// LSS depth distribution, float32 [B, N, D_bins, h, w] (softmax over bins);
  /// undefined for other view transformers.
  at::Tensor depth;
  /// BEV features, float32 [B, C_bev, H_bev, W_bev] (row 0 = ymin).
  at::Tensor bev;
  /// VPPSM's point pre-selection of the one-to-one queries: int64 [B, Q, P]
  /// flat BEV cell of each point query, and float [B, Q·P, 2] its
  /// normalised (u, v) reference point (no gradient); undefined without VPPSM.
  at::Tensor vppsm_indices;
  at::Tensor vppsm_reference_points;
  /// float [B, N, 3, H, W]: the images the backbone received (after
  /// GridMask); only with ForwardOptions::keep_backbone_input.
  at::Tensor backbone_images;
  /// MapTRv2's auxiliary segmentation logits (model.aux_seg; training-mode
  /// forwards only, undefined otherwise): BEV float32 [B, S, H_bev, W_bev]
  /// and perspective float32 [B, N, S, h, w] on the last FPN level's grid
  /// (S = model.aux_seg.classes).
  at::Tensor seg;
  at::Tensor pv_seg;
};

}  // namespace dtcl::models
