# @package _global_
# Stage-1 row "traj20" of the paper: privileged=traj, trajectory length 20, proximity heads false.
exp_name: traj20
model:
  privileged: traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 20
