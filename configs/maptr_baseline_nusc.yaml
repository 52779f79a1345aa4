# The MapTR baseline on nuScenes (every DTCLMapper module off).
_base_: [_base_/default_runtime.yaml, _base_/data_nusc.yaml, _base_/model_maptr.yaml]
name: maptr_baseline_nusc
train:
  epochs: 24
