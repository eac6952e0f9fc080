# @package _global_
# Stage-1 row "proximity" of the paper: privileged=none, trajectory length 0, proximity heads true.
exp_name: proximity
model:
  privileged: none
  traj_encoder: mlp
  proximity: true
transforms:
  traj_length: 0
