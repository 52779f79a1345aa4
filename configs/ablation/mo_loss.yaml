# Map-occupancy loss type (paper's MO-loss ablation): L1, Dice, IoU.
name: mo_loss
description: "MCL map-occupancy loss type."
variants:
  - {name: L1, set: [loss.mcl.variant=l1]}
  - {name: Dice, set: [loss.mcl.variant=dice]}
  - {name: IoU, set: [loss.mcl.variant=iou]}
