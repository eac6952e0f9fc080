# @package _global_
# The paper's ORCA table, stage 1, on the study's task by itself: env=search with ORCA
# humanoids (they avoid each other, the robot and the furniture; env.human_avoidance=orca
# and env.waypoint_radius=0.2, as env=orca), the Baseline and SDA (traj20_robot), the
# study's batch shape and CNN, seed 0, 1.024M frames. The rows without ORCA are the
# study's runs at the same budget (results/study/budget/).
#   train:    python train.py -m +sweep=table_orca resume=auto
#   evaluate: python -m study.paper_tables evaluate --tables orca
# Budget: 1.024M frames per run, ~20 min each at ~900 frames/s (one thread on an AMD EPYC).
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
total_frames: 1024000
checkpoint_every: 102400
env:
  human_avoidance: orca
  waypoint_radius: 0.2
hydra:
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_orca_seed${seed}
  sweeper:
    params:
      env: search
      +exp: baseline,traj20_robot
      seed: 0
