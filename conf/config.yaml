# Training config; schema sda.config.TrainConfig (a wrong key or type fails at start).
# Groups: env/, model/, algo/, logger/, and exp/ (one file per stage-1 row of the paper).
defaults:
  - train_schema
  - env: train
  - model: sda
  - algo: ppo
  - logger: offline
  - _self_

exp_name: default
stage: 1
total_frames: 20000
checkpoint_every: 10000
resume: false
seed: 0
device: cpu
