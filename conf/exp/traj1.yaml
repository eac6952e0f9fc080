# @package _global_
# Stage-1 row "traj1" of the paper: privileged=traj, trajectory length 1, proximity heads false.
exp_name: traj1
model:
  privileged: traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 1
