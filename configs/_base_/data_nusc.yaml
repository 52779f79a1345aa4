# nuScenes in the LIDAR_TOP model frame (x right, y forward): 30 x 60 m.
# Point `root` at a raw nuScenes download (v1.0-trainval + maps/expansion 1.3);
# `dtcl prepare CONFIG` caches the split index and GT (optional).
data:
  dataset: nuscenes
  version: v1.0-trainval
  train_split: train
  val_split: val
  pc_range: [-15.0, -30.0, 15.0, 30.0]
  classes: [divider, ped_crossing, boundary]
  num_points: 20
  history_frames: 1
  # MapTR's camera order (the model's view index).
  cameras: [CAM_FRONT, CAM_FRONT_RIGHT, CAM_FRONT_LEFT, CAM_BACK, CAM_BACK_LEFT, CAM_BACK_RIGHT]
  image_scale: 0.5          # 1600x900 -> 800x450, padded to 800x480
  pad_divisor: 32
  img_mean: [123.675, 116.28, 103.53]
  img_std: [58.395, 57.12, 57.375]
  photometric_aug: true
  rasters: true             # VPPSM instance / semantic masks, 200 x 100 at 0.3 m
  bev_h: 200
  bev_w: 100
  raster_thickness: 3
  depth: false              # LiDAR depth maps (LSS depth supervision, -l models)
  depth_min: 1.0
  depth_max: 35.0
  max_orderings: 19
  skip_bad_samples: false
