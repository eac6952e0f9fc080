# @package _global_
# The diagnosis row of the study: SDA stage 1 with the paper's world-frame
# trajectory ("traj20"), one training seed, the same budget and task as sweeps/study.yaml,
# into results/study/traj20_seed0. It shows whether the paper's input is used at all here.
#   train:    python train.py -m +sweep=study_paper_frame resume=auto
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
total_frames: 5120000
checkpoint_every: 204800
snapshot_every: 1024000
hydra:
  sweep:
    dir: results/study
    subdir: ${exp_name}_seed${seed}
  sweeper:
    params:
      env: search
      seed: 0
      +exp: traj20
