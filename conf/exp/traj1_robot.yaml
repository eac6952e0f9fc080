# @package _global_
# The trajectory-length ablation on the study's task: traj1 with the trajectory in the
# robot's current frame (as traj20_robot, the N = 20 row), N = 1.
exp_name: traj1_robot
model:
  privileged: traj
  traj_encoder: mlp
  proximity: false
transforms:
  traj_length: 1
  traj_frame: robot
