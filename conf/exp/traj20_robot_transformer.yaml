# @package _global_
# The trajectory-encoder ablation on the study's task: traj20_robot with the Transformer
# trajectory encoder in place of the 3-layer MLP.
exp_name: traj20_robot_transformer
model:
  privileged: traj
  traj_encoder: transformer
  proximity: false
transforms:
  traj_length: 20
  traj_frame: robot
