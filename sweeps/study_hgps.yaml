# @package _global_
# The study's optional row: the Baseline
# given the humanoid's GPS (privileged, the paper's Table 1 "Baseline, GT hGPS" row), three
# training seeds, the same budget and task as sweeps/study.yaml, into results/study/.
#   train:    python train.py -m +sweep=study_hgps resume=auto   (after the other rows)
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
      seed: 0,1,2
      +exp: baseline_hgps
