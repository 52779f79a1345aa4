# DTCLMapper-l model: the DTCLMapper-b model with the LSS view transformer
# (model.md §3.3): camera-aware DepthNet, 68 depth bins over [1, 35) m,
# pooling at 0.15 m then a stride-2 block to the BEV grid; depth output for
# the depth loss ("LSS+DepthGT").
_base_: [model_dtcl_b.yaml]
model:
  view_transformer:
    kind: lss
    lss:
      dbound: [1.0, 35.0, 0.5]
      z_range: [-10.0, 10.0]
      downsample: 2
      aspp_mid: 96
loss:
  # spec/model.md §3.3's reduction: BCE over every bin of a foreground cell.
  # (MapTRv2's LSSTransform, and DTCLMapper's release copy of it, reduce
  # over the true bin only: form true_bin, as configs/maptrv2_nusc.yaml.)
  depth: {enabled: true, form: all_bins}
data:
  depth: true
