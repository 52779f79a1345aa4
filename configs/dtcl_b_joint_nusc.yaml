# DTCLMapper-b on nuScenes with MapTR-v1's joint self-attention: every
# decoder layer attends over all (50 + 300) x 20 = 7000 point queries at once
# (spec model.md §4.1), the 300 one-to-many instances blocked from the 50
# one-to-one ones by the hybrid mask, instead of MapTRv2's decoupled
# inter-/intra-instance attention of dtcl_b_nusc. The attention runs tiled
# with an online softmax (model.decoder.memory_efficient_attention, the
# default): the plain formula would hold 8 x 7000 x 7000 floats = 1.57 GB per
# score tensor per layer and does not fit a 24 GB machine; docs/training.md
# has the measured step.
_base_: [_base_/default_runtime.yaml, _base_/data_nusc.yaml, _base_/model_dtcl_b.yaml,
         _base_/schedule_24e.yaml]
name: dtcl_b_joint_nusc
model:
  decoder:
    decoupled_self_attention: false
