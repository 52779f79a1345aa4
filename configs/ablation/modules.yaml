# Module ablation (paper Table IV): MapTR-style baseline, then VPPSM, AIFCL,
# MCL and the geometric position encoding added one at a time.
name: modules
description: "Module ablation: baseline, +VPPSM, +AIFCL, +MCL, +PE (paper Table IV)."
variants:
  - name: baseline
    set: [model.vppsm.enabled=false, loss.vppsm.enabled=false, model.vppsm.position_encoding=false,
          loss.aifcl.enabled=false, loss.mcl.enabled=false]
  - name: +VPPSM
    set: [model.vppsm.position_encoding=false, loss.aifcl.enabled=false, loss.mcl.enabled=false]
  - name: +AIFCL
    set: [model.vppsm.position_encoding=false, loss.mcl.enabled=false]
  - name: +MCL
    set: [model.vppsm.position_encoding=false]
  - name: +PE
    set: []
