# DTCLMapper-b model (paper §III, model.md §3.2, §4, §5): ResNet-50 (frozen
# stem + layer1, BN in eval mode), one-level FPN, GKT encoder with one layer,
# VPPSM with the geometric PE, 6 decoder layers with 50 x 20 queries, 300
# one-to-many queries (K = 6) in training. The BEV grid, the range and the
# classes come from the data section. The backbone starts from torchvision's
# ImageNet ResNet-50 (weights/resnet50-0676ba61.pth, or $DTCL_WEIGHTS/...;
# docs/models.md says where to get it); `--set model.backbone.pretrained=none`
# trains from scratch on purpose.
# Self-attention is MapTRv2's decoupled form (inter-instance, then
# intra-instance): the paper's T = 300 hybrid queries come from MapTRv2, which
# applies their block mask in that layer, and the MapTR-v1 joint form over
# (50 + 300) x 20 = 7000 point queries needs 1.57 GB per score tensor per layer
# (a training step does not fit in 24 GB on a CPU; docs/training.md). The
# released code's joint form with T = 0 is
#   --set model.decoder.decoupled_self_attention=false --set model.hybrid.num_queries=0
# Training masks the camera images with GridMask as MapTR and MapTRv2 do
# (use_grid_mask=True: prob 0.7, ratio 0.5, mode 1).
model:
  grid_mask: {enabled: true, prob: 0.7, ratio: 0.5, mode: 1}
  embed_dims: 256
  num_queries: 50
  num_points_per_line: 20
  num_decoder_layers: 6
  contrastive_dims: 256
  fusion: {kind: none}
  backbone:
    depth: 50
    frozen_stages: 1
    norm_eval: true
    out_indices: [3]
    pretrained: weights/resnet50-0676ba61.pth
  fpn_out_levels: 1
  view_transformer:
    kind: gkt
    gkt:
      num_layers: 1
      num_points_in_pillar: 4
      z_range: [-2.0, 2.0]
      ffn_dims: 512
      dropout: 0.1
      use_can_bus: true
      kernel: [3, 5]
  decoder:
    num_heads: 8
    num_points: 4
    ffn_dims: 512
    dropout: 0.1
    decoupled_self_attention: true
  vppsm:
    enabled: true
    position_encoding: true
    weight_module: true
    point_order: principal_axis
  hybrid:
    num_queries: 300
# DTCLMapper-b's losses (paper Eq. 19): detection, one-to-many (K = 6), VPPSM
# instance + semantic, AIFCL, MCL.
loss:
  one2many: {enabled: true, weight: 1.0, repeats: 6}
  vppsm: {enabled: true}
  aifcl: {enabled: true}
  mcl: {enabled: true}
  depth: {enabled: false}
