# @package _global_
# The trajectory-length ablation on the study's task: traj50 with the trajectory in the
# robot's current frame (as traj20_robot, the N = 20 row), N = 50.
exp_name: traj50_robot
model:
  privileged: traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 50
  traj_frame: robot
