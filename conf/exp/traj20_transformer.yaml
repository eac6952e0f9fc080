# @package _global_
# Stage-1 row "traj20_transformer" of the paper: privileged=traj, trajectory length 20, proximity heads false.
exp_name: traj20_transformer
model:
  privileged: traj
  traj_encoder: transformer
  proximity: false
transforms:
  traj_length: 20
