# @package _global_
# Stage-1 row "traj50" of the paper: privileged=traj, trajectory length 50, proximity heads false.
exp_name: traj50
model:
  privileged: traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 50
