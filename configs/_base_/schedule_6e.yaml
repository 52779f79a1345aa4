# The paper's Argoverse 2 schedule: the 24-epoch recipe shortened to 6 epochs.
_base_: schedule_24e.yaml
train:
  epochs: 6
  eval_interval: 1
