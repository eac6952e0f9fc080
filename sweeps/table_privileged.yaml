# @package _global_
# The paper's privileged-information table (Table 2), stage 1, on the study's task by
# itself: env=search, the study's batch shape and CNN, seed 0, 1.024M frames. Rows: hGPS
# raw (baseline_hgps), hGPS + trajectory raw (hgps_traj_robot), and the two latents
# stage 2 can adapt, hGPS_A (hgps_latent) and hGPS_A + traj_A (hgps_traj_latent_robot);
# trajectories in the robot's frame. The trajectory row they are compared with is the
# study's traj20_robot_seed0 at the same budget (its evaluation under results/study/budget/).
#   train:    python train.py -m +sweep=table_privileged resume=auto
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
      +exp: baseline_hgps,hgps_traj_robot,hgps_latent,hgps_traj_latent_robot
      seed: 0
