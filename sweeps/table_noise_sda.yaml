# @package _global_
# The paper's noise table, SDA: the study's stage-2 run (results/study/
# traj20_robot_stage2_seed0) fine-tuned 1.024M frames more with each noise type
# (conf/noise/): the adapter learns to infer z from noisy inputs while the stage-1 policy
# stays frozen, as stage 2 keeps it. The study's batch shapes, CNN and stage-2 sub-envs.
#   train:    python train.py -m +sweep=table_noise_sda resume=auto
#   evaluate: python -m study.paper_tables evaluate --tables noise
# Budget: 1.024M frames per noise type, ~40 min each (one thread on an AMD EPYC).
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
stage: 2
stage1_checkpoint: results/study/${exp_name}_seed${seed}
init_from: results/study/${exp_name}_stage2_seed${seed}
total_frames: 1024000
checkpoint_every: 102400
stage2:
  num_envs: 32
hydra:
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_stage2_${hydra:runtime.choices.noise}_seed${seed}
  sweeper:
    params:
      env: search
      +exp: traj20_robot
      +noise: depth,bbox,actuators,all
      seed: 0
