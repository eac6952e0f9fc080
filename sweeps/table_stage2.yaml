# @package _global_
# Stage 2 of the ablation tables' rows that have a latent (trajectory length N = 1, 5, 20, 50;
# the Transformer encoder; z from hGPS and z from hGPS + trajectory), each on its own
# 1.024M-frame stage-1 run under results/tables/runs/ (N = 20: +sweep=table_traj's
# traj20_robot_seed0, retrained at that budget because the study kept no weights at 1.024M).
# The study's stage-2 recipe that follows on env=search (sweeps/study_stage2_boxes.yaml: the
# DAgger mix, the relative loss, the detector boxes in psi's history), 1.024M frames, seed 0.
#   train:    python train.py -m +sweep=table_traj resume=auto      (the stage-1 runs, first)
#             python train.py -m +sweep=table_privileged resume=auto
#             python train.py -m +sweep=table_stage2 hydra/launcher=local resume=auto
#   evaluate: python -m study.paper_tables evaluate --tables traj_length,traj_encoder,privileged
# Budget: 1.024M frames per run, ~30 min each (one thread on an AMD EPYC).
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
stage: 2
stage1_checkpoint: results/tables/runs/${exp_name}_seed${seed}
total_frames: 1024000
checkpoint_every: 102400
stage2:
  loss: relative
  expert_share: 0.5
  history_inputs: [perception, bbox]
hydra:
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_stage2_seed${seed}
  sweeper:
    params:
      env: search
      +exp: traj20_robot,traj1_robot,traj5_robot,traj50_robot,traj20_robot_transformer,hgps_latent,hgps_traj_latent_robot
      seed: 0
