# @package _global_
# Trajectory-length ablation (N = 1, 5, 20, 50), three training seeds each.
hydra:
  sweeper:
    params:
      +exp: traj1,traj5,traj20,traj50
      seed: 0,1,2
