# DTCLMapper-b on Argoverse 2: ego frame (x forward, y left), 60 x 30 m,
# 7 ring cameras, BEV 100 rows (y) x 200 columns (x).
_base_: [_base_/default_runtime.yaml, _base_/model_dtcl_b.yaml]
name: dtcl_b_av2
data:
  dataset: av2
  pc_range: [-30.0, -15.0, 30.0, 15.0]
  classes: [divider, ped_crossing, boundary]
  num_points: 20
  history_frames: 1
  bev_h: 100
  bev_w: 200
train:
  epochs: 6
