# Runtime defaults shared by every config.
seed: 0
train:
  num_threads: 0
  device: cpu
