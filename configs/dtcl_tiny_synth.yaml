# DTCLMapper-tiny on the built-in synthetic world (`dtcl synth`, `dtcl demo`):
# a model small enough to train on 2 CPU cores in minutes. `dtcl synth DIR`
# writes DIR/config.yaml with `_base_:` pointing here and data.root = DIR.
# Small ResNet-18 (width 16) read at stride 8 (out_indices [1]: a 16 x 24
# feature map per camera; stride 32 would leave 4 x 6), a 50 x 25 BEV (1.2 m
# cells over 30 x 60 m, matched by data.bev_h / bev_w for the rasters), 2
# decoder layers, 30 queries of 10 points (the synthetic samples have up to
# 18 GT instances; the one-to-one matching needs spare queries), half-size
# tiny images (192 x 108 padded to 192 x 128), lr 1.2e-3 (twice 6e-4 trained
# faster on this data: mAP 0.0021 vs 0.0007 after 260 steps).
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
  max_orderings: 10
model:
  embed_dims: 64
  num_queries: 30
  num_points_per_line: 10
  num_decoder_layers: 2
  contrastive_dims: 32
  backbone:
    depth: 18
    base_width: 16
    frozen_stages: -1
    norm_eval: false
    out_indices: [1]
  view_transformer:
    kind: gkt
    gkt:
      num_layers: 1
      ffn_dims: 128
      dropout: 0.0
  decoder:
    num_heads: 4
    num_points: 4
    ffn_dims: 128
    dropout: 0.0
    # The plain attention formula: the demo's measured trajectory (the tiled
    # kernel rounds differently; at these sizes it saves no memory).
    memory_efficient_attention: false
  vppsm:
    trunk_width: 16
    head_channels: 32
train:
  # The demo's schedule: 15 epochs of the 128-scene demo world (1030 train
  # samples, 515 steps each, 7725 steps), ~17 min at ~0.13 s/step on 2
  # idle cores. The run is seeded and deterministic at a fixed thread count
  # (num_threads), so the schedule, not the machine's load, fixes the
  # score; time_budget_minutes is only a safety stop (`dtcl demo --minutes`)
  # that the demo reports when it fires.
  epochs: 15
  num_threads: 2
  # Direct 3x3 convolutions: at these widths (16-64 channels, small maps)
  # Winograd saves nothing (0.103 against 0.104 s a step), and direct keeps
  # the demo's measured trajectory.
  conv_algorithm: direct
  accumulate: 1
  clip_grad_norm: 35.0
  eval_interval: 5
  log_interval: 5
  time_budget_minutes: 45
  # The demo's measured trajectory keeps norms and biases out of the weight
  # decay (the real configs decay every parameter, as mmcv's default).
  optimizer:
    lr: 1.2e-3
    weight_decay: 0.01
    backbone_lr_mult: 1.0
    no_decay_norm: true
    no_decay_bias: true
  schedule:
    warmup_iters: 50
    warmup_ratio: 0.333333
    min_lr_ratio: 1.0e-2
    by_epoch: false
  checkpoint:
    interval_epochs: 1
    keep_last: 2
    save_best: true
