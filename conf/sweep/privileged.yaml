# @package _global_
# Privileged-information ablation: hGPS, trajectory, both; three training seeds each.
hydra:
  sweeper:
    params:
      +exp: baseline_hgps,traj20,hgps_traj
      seed: 0,1,2
