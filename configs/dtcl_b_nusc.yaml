# DTCLMapper-b on nuScenes: ResNet-50, GKT encoder (1 layer), 6 decoder layers,
# 50 x 20 queries, BEV 200 x 100.
_base_: [_base_/default_runtime.yaml, _base_/data_nusc.yaml]
name: dtcl_b_nusc
model:
  embed_dims: 256
  num_queries: 50
  num_points_per_line: 20
  num_decoder_layers: 6
train:
  epochs: 24
