# DTCLMapper-tiny on the built-in synthetic world (`dtcl synth`, `dtcl demo`):
# a model small enough to train on 2 CPU cores in minutes. `dtcl synth DIR`
# writes DIR/config.yaml with `_base_:` pointing here and data.root = DIR.
_base_: [_base_/default_runtime.yaml, _base_/data_nusc.yaml]
name: dtcl_tiny_synth
data:
  version: v1.0-mini
  num_points: 10
  batch_size: 2
  num_workers: 1
  image_scale: 0.5
  photometric_aug: false
  bev_h: 50
  bev_w: 25
  raster_thickness: 1
model:
  embed_dims: 64
  num_queries: 20
  num_points_per_line: 10
  num_decoder_layers: 2
train:
  epochs: 12
  num_threads: 2
  accumulate: 1
  clip_grad_norm: 35.0
  eval_interval: 2
  log_interval: 5
  time_budget_minutes: 25
  optimizer:
    lr: 6.0e-4
    weight_decay: 0.01
    backbone_lr_mult: 1.0
  schedule:
    warmup_iters: 50
    warmup_ratio: 0.333333
    min_lr_ratio: 1.0e-2
    by_epoch: false
  checkpoint:
    interval_epochs: 1
    keep_last: 2
    save_best: true
