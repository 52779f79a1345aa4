# View transformer: GKT, BEVFormer deformable attention, LSS with and without
# depth supervision.
name: view_transformer
description: "View transformer: GKT / BEVFormer / LSS / LSS + depth supervision."
variants:
  - {name: GKT, set: [model.view_transformer.kind=gkt]}
  - {name: BEVFormer, set: [model.view_transformer.kind=bevformer]}
  - {name: LSS, set: [model.view_transformer.kind=lss, loss.depth.enabled=false]}
  - {name: LSS+depth, set: [model.view_transformer.kind=lss, loss.depth.enabled=true, data.depth=true]}
