# MapTRv2 R50 on nuScenes, 24 epochs (hustvl/MapTR, branch maptrv2,
# projects/configs/maptrv2/maptrv2_nusc_r50_24ep.py): ResNet-50 (frozen stem +
# layer1, BN in eval mode), one-level FPN, the LSS encoder (BEVDepth DepthNet,
# 68 depth bins over [1, 35) m, pooling at 0.15 m over z in [-10, 10) m, then a
# stride-2 block to the 200 x 100 BEV), 6 decoder layers with decoupled
# self-attention (inter-instance, then intra-instance), 50 one-to-one and 300
# one-to-many instance queries (the latter in training only) x 20 points.
# MapTRv2's auxiliary BEV / perspective segmentation heads are training-only:
# they are not built, and `dtcl convert-weights --from maptrv2` drops them.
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
loss:
  one2many: {enabled: true, repeats: 6}
  depth: {enabled: true}
data:
  depth: true
