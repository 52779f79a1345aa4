# AIFCL: the number v of aggregated instance embeddings per class.
name: max_v
description: "AIFCL max v (instances per class in the contrastive loss)."
variants:
  - {name: v=1, set: [loss.aifcl.max_v=1]}
  - {name: v=2, set: [loss.aifcl.max_v=2]}
  - {name: v=3, set: [loss.aifcl.max_v=3]}
  - {name: v=4, set: [loss.aifcl.max_v=4]}
  - {name: v=5, set: [loss.aifcl.max_v=5]}
