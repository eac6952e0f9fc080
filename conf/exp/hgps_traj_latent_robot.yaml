# @package _global_
# The privileged-information table's "hGPS_A + traj_A" row on the study's task: hGPS and
# the 20-step trajectory in the robot's current frame encoded together into the latent
# z = mu(traj, hGPS), so stage 2 can learn to infer it.
exp_name: hgps_traj_latent_robot
model:
  privileged: hgps_traj_latent
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 20
  traj_frame: robot
