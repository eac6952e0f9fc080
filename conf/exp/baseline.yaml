# @package _global_
# Stage-1 row "baseline" of the paper: privileged=none, trajectory length 0, proximity heads false.
exp_name: baseline
model:
  privileged: none
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 0
