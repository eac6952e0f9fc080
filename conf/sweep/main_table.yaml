# @package _global_
# Stage-1 rows of the paper's main table, three training seeds each:
#   python train.py -m +sweep=main_table total_frames=...
hydra:
  sweeper:
    params:
      +exp: baseline,baseline_hgps,proximity,proximity_hgps,traj20
      seed: 0,1,2
