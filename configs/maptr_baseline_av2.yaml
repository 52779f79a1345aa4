# The MapTR baseline on Argoverse 2 (every DTCLMapper module off).
_base_: [_base_/default_runtime.yaml, _base_/model_maptr.yaml]
name: maptr_baseline_av2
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
