# @package _global_
# Stage-1 row "hgps_traj" of the paper: privileged=hgps_traj, trajectory length 20, proximity heads false.
exp_name: hgps_traj
model:
  privileged: hgps_traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 20
