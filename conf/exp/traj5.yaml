# @package _global_
# Stage-1 row "traj5" of the paper: privileged=traj, trajectory length 5, proximity heads false.
exp_name: traj5
model:
  privileged: traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 5
