# Temporal fusion: none, BEV self-attention, GRU, and DTCLMapper's temporal
# consistency losses (AIFCL + MCL) without feature fusion.
name: temporal_fusion
description: "Temporal fusion: none / BEV self-attention / GRU / consistency (AIFCL + MCL)."
variants:
  - name: none
    set: [model.fusion.kind=none, loss.aifcl.enabled=false, model.contrastive_dims=0,
          loss.mcl.enabled=false, data.history_frames=0]
  - name: self-attention
    set: [model.fusion.kind=self_attention, loss.aifcl.enabled=false, model.contrastive_dims=0,
          loss.mcl.enabled=false]
  - name: GRU
    set: [model.fusion.kind=gru, loss.aifcl.enabled=false, model.contrastive_dims=0,
          loss.mcl.enabled=false]
  - name: consistency
    set: [model.fusion.kind=none]
