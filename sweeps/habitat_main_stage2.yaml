# @package _global_
# Stage 2 of the main comparison on Habitat's task (sweeps/habitat_main.yaml): the adapter,
# the paper's recipe (the stage-2 defaults), on each SDA stage-1 run, 1.024M frames each
# (as the env=search study's stage 2), into results/habitat_main/traj20_robot_stage2_seedN.
#   train:    python train.py -m +sweep=habitat_main_stage2 resume=auto   (after +sweep=habitat_main)
#   evaluate: python evaluate.py agent=stage2 checkpoints=[RUN_seed0,RUN_seed1,RUN_seed2]
#             +env=habitat env.split=test episodes=100 num_envs=10
stage: 2
stage1_checkpoint: results/habitat_main/${exp_name}_seed${seed}
total_frames: 1024000
stage2:
  updates_per_batch: 8  # as these runs trained (the default is 4 since)
checkpoint_every: 102400
logger:
  backends: [csv]
  progress: false
hydra:
  sweep:
    dir: results/habitat_main
    subdir: ${exp_name}_stage2_seed${seed}
  sweeper:
    params:
      seed: 0,1,2
      +exp: traj20_robot
      +recipe: habitat_task
