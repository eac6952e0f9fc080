# @package _global_
# Stage 2 of the main comparison on Habitat's task, the boxes recipe: the study's best
# stage 2 on env=search (sweeps/study_stage2_boxes.yaml: half the sub-envs act with the true
# z, the relative loss, the detector boxes in psi's history), on each SDA stage-1 run of
# sweeps/habitat_main.yaml, 1.024M frames each, into results/habitat_main/traj20_robot_stage2_boxes_seedN.
#   train:    python train.py -m +sweep=habitat_main_stage2_boxes resume=auto   (after +sweep=habitat_main)
#   evaluate: python evaluate.py agent=stage2 checkpoints=[RUN_seed0,RUN_seed1,RUN_seed2]
#             +env=habitat env.split=test episodes=100 num_envs=10
stage: 2
stage1_checkpoint: results/habitat_main/${exp_name}_seed${seed}
total_frames: 1024000
checkpoint_every: 102400
stage2:
  updates_per_batch: 8  # as these runs trained (the default is 4 since)
  loss: relative
  expert_share: 0.5
  history_inputs: [perception, bbox]
logger:
  backends: [csv]
  progress: false
hydra:
  sweep:
    dir: results/habitat_main
    subdir: ${exp_name}_stage2_boxes_seed${seed}
  sweeper:
    params:
      seed: 0,1,2
      +exp: traj20_robot
      +recipe: habitat_task
