# @package _global_
# The privileged-information table's "hGPS + traj" row on the study's task: the humanoid's
# GPS (distance, bearing) and its 20-step trajectory in the robot's current frame, both
# fed raw, as hgps_traj does with the paper's world-frame trajectory.
exp_name: hgps_traj_robot
model:
  privileged: hgps_traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 20
  traj_frame: robot
