# @package _global_
# Stage-1 row "proximity_hgps" of the paper: privileged=hgps, trajectory length 0, proximity heads true.
exp_name: proximity_hgps
model:
  privileged: hgps
  traj_encoder: mlp
  proximity: true
transforms:
  traj_length: 0
