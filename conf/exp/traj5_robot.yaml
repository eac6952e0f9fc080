# @package _global_
# The trajectory-length ablation on the study's task: traj5 with the trajectory in the
# robot's current frame (as traj20_robot, the N = 20 row), N = 5.
exp_name: traj5_robot
model:
  privileged: traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 5
  traj_frame: robot
