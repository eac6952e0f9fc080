# @package _global_
# Stage 2 of the study: the adapter on each SDA stage-1 run of +sweep=study,
# 1.024M frames each, into results/study/traj20_robot_stage2_seedN.
#   train:    python train.py -m +sweep=study_stage2 resume=auto   (after +sweep=study)
#   evaluate: python -m study.main_table --study search
# Budget: 1.024M frames at 446 frames/s (2 threads, benchmarks/train_speed.py) ~40 min per run, longer in a
# one-thread lane; the paper trains stage 2 for 5M frames.
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
stage: 2
stage1_checkpoint: results/study/${exp_name}_seed${seed}
total_frames: 1024000
checkpoint_every: 102400
stage2:
  num_envs: 32  # the stage-2 default before it became 64
hydra:
  sweep:
    dir: results/study
    subdir: ${exp_name}_stage2_seed${seed}
  sweeper:
    params:
      env: search
      seed: 0,1,2
      +exp: traj20_robot
