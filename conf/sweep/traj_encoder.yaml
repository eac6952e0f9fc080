# @package _global_
# Trajectory encoder: 3-layer MLP vs Transformer; three training seeds each.
hydra:
  sweeper:
    params:
      +exp: traj20,traj20_transformer
      seed: 0,1,2
