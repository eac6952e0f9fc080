# @package _global_
# The paper's trajectory-length (N = 1, 5, 50) and trajectory-encoder (Transformer) tables,
# stage 1, on the study's task by themselves: env=search, the trajectory in the robot's
# frame, the study's batch shape and CNN, seed 0, 1.024M frames. The N = 20 MLP row they
# are compared with is the study's traj20_robot_seed0 at the same budget (its evaluation
# under results/study/budget/); traj20_robot is trained here too, at 1.024M, as the stage-1 run
# of the N = 20 row's stage 2 (+sweep=table_stage2): the study kept no weights at that budget.
#   train:    python train.py -m +sweep=table_traj resume=auto
#   evaluate: python -m study.paper_tables evaluate    (then: python -m study.paper_tables write)
# Budget: 1.024M frames per run, ~20 min at ~900 frames/s (one thread on an AMD EPYC).
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
total_frames: 1024000
checkpoint_every: 102400
hydra:
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_seed${seed}
  sweeper:
    params:
      env: search
      +exp: traj1_robot,traj5_robot,traj50_robot,traj20_robot_transformer,traj20_robot
      seed: 0
