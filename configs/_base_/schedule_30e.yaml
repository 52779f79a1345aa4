# The released code's schedule (30 epochs despite the `_24e` file name).
_base_: schedule_24e.yaml
train:
  epochs: 30
