# MapTRv2 R50 on nuScenes, 24 epochs (hustvl/MapTR, branch maptrv2,
# projects/configs/maptrv2/maptrv2_nusc_r50_24ep.py): ResNet-50 (frozen stem +
# layer1, BN in eval mode), one-level FPN, the LSS encoder (BEVDepth DepthNet,
# 68 depth bins over [1, 35) m, pooling at 0.15 m over z in [-10, 10) m, then a
# stride-2 block to the 200 x 100 BEV), 6 decoder layers with decoupled
# self-attention (inter-instance, then intra-instance), 50 one-to-one and 300
# one-to-many instance queries (the latter in training only) x 20 points.
# Its auxiliary supervision (aux_seg_cfg and the losses of the config):
# a BEV segmentation head on the BEV features and a perspective one on the
# last FPN level (Conv3x3 - ReLU - Conv1x1, 1 class; training-only outputs),
# trained by BCE-with-logits against the GT lines drawn on the 200 x 100 BEV
# canvas (thickness 3) and projected into each camera's 1/32 feature grid at
# z = -1.6 m (thickness 1): loss_seg (pos_weight 4.0, weight 1.0) and
# loss_pv_seg (pos_weight 1.0, weight 2.0); the depth loss in MapTRv2's
# true-bin form (x 3.0). `dtcl convert-weights --from maptrv2` maps both
# heads and drops the pos_weight buffers of the BCE losses.
# docs/models.md lists what of its computation is matched and what is not.
_base_: [_base_/default_runtime.yaml, _base_/data_nusc.yaml, _base_/model_maptr.yaml,
         _base_/schedule_24e.yaml]
name: maptrv2_nusc
model:
  view_transformer:
    kind: lss
    lss:
      dbound: [1.0, 35.0, 0.5]
      z_range: [-10.0, 10.0]
      downsample: 2
      aspp_mid: 96
      voxel_trunc: true     # MapTRv2 LSSTransform bev_pool: .long() truncates
      geometry: maptrv2     # static camera2ego, ego->lidar, original K (get_geometry_v1)
  decoder:
    decoupled_self_attention: true
  hybrid:
    num_queries: 300
  aux_seg: {bev: true, pv: true, classes: 1}    # use_aux_seg, bev_seg, pv_seg, seg_classes
loss:
  one2many: {enabled: true, repeats: 6}
  depth: {enabled: true, weight: 3.0, form: true_bin}   # loss_depth_weight 3.0
  seg: {enabled: true, pos_weight: 4.0, weight: 1.0}
  pv_seg: {enabled: true, pos_weight: 1.0, weight: 2.0}
data:
  depth: true
  aux_seg: {bev: true, pv: true, bev_thickness: 3, pv_thickness: 1, pv_down_sample: 32,
            pv_z: -1.6}
