# @package _global_
# Stage-1 row "baseline_hgps" of the paper: privileged=hgps, trajectory length 0, proximity heads false.
exp_name: baseline_hgps
model:
  privileged: hgps
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 0
