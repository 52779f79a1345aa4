# MapTRv2 R50 on Argoverse 2, 6 epochs (hustvl/MapTR, branch maptrv2,
# projects/configs/maptrv2/maptrv2_av2_3d_r50_6ep.py): the network of
# maptrv2_nusc.yaml on the 7 ring cameras (scaled by 0.3, padded to
# 640 x 640) over the 60 x 30 m ego-frame range, BEV 100 x 200. Its LSS
# pools over z in [-5, 3) m (voxel_size z = 8, pc_range z) and it has no
# depth supervision: its train pipeline loads no LiDAR (no gt_depth), so
# get_depth_loss is never called. The auxiliary BEV / perspective
# segmentation heads and losses are those of nuScenes (pos_weight 4.0 /
# 1.0, weight 1.0 / 2.0, BEV thickness 3, perspective thickness 1 at 1/32).
# Schedule: AdamW, warm-up over 200 iterations from lr/3, cosine to
# lr x 1e-3, clip 35, evaluation and a checkpoint every epoch.
# Differs from it (docs/models.md): MapTRv2's AV2 model is 3-D (z_cfg
# pred_z_flag / gt_z_flag, code_size 3: the points carry z); ours predicts
# 2-D points, and its perspective masks project each GT vertex at its own z
# where ours, whose GT is 2-D, projects the lines at one height
# (data.aux_seg.pv_z: 0 m in the ego frame, our choice).
_base_: [_base_/default_runtime.yaml, _base_/data_av2.yaml, _base_/model_maptr.yaml,
         _base_/schedule_6e.yaml]
name: maptrv2_av2
model:
  view_transformer:
    kind: lss
    lss:
      dbound: [1.0, 35.0, 0.5]
      z_range: [-5.0, 3.0]
      downsample: 2
      aspp_mid: 96
      voxel_trunc: true     # MapTRv2 LSSTransform bev_pool: .long() truncates
      geometry: maptrv2     # static camera2ego, ego->lidar (AV2: identity), original K
  decoder:
    decoupled_self_attention: true
  hybrid:
    num_queries: 300
  aux_seg: {bev: true, pv: true, classes: 1}
loss:
  one2many: {enabled: true, repeats: 6}
  depth: {enabled: false}
  seg: {enabled: true, pos_weight: 4.0, weight: 1.0}
  pv_seg: {enabled: true, pos_weight: 1.0, weight: 2.0}
data:
  depth: false
  aux_seg: {bev: true, pv: true, bev_thickness: 3, pv_thickness: 1, pv_down_sample: 32,
            pv_z: 0.0}
train:
  schedule:
    warmup_iters: 200
  checkpoint:
    interval_epochs: 1
