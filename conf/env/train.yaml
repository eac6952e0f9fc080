# The paper's task on the training scenes (see sda/sim/config.py for every field).
defaults:
  - reward: sda
  - _self_
