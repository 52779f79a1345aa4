# nuScenes in the LIDAR_TOP model frame (x right, y forward): 30 x 60 m.
data:
  dataset: nuscenes
  version: v1.0-trainval
  train_split: train
  val_split: val
  pc_range: [-15.0, -30.0, 15.0, 30.0]
  classes: [divider, ped_crossing, boundary]
  num_points: 20
  history_frames: 1
