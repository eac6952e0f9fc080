# @package _global_
# The study's budget table, extended to twice its budget: the study's stage-1 runs of the
# Baseline and SDA (results/study/{baseline,traj20_robot}_seed0, 5.12M frames on env=search)
# continued 5.12M frames more to 10.24M, with weights-only snapshots every 1.024M frames
# (a snapshot at 1.024M here is the study's run at 6.144M). The study's runs kept weights
# only, so the continuation starts a fresh Adam optimiser at the same constant learning
# rate (algo.anneal_lr is off): its moments re-estimate within a few updates.
#   train:    python train.py -m +sweep=table_budget resume=auto
#   evaluate: python -m study.paper_tables evaluate --tables budget
# Budget: 5.12M frames per run, ~95 min each at ~900 frames/s (one thread on an AMD EPYC).
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
stage: 1
init_from: results/study/${exp_name}_seed${seed}
total_frames: 5120000
checkpoint_every: 204800
snapshot_every: 1024000
hydra:
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_budget_seed${seed}
  sweeper:
    params:
      env: search
      +exp: baseline,traj20_robot
      seed: 0
