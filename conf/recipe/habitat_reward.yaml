# @package _global_
# One factor of Habitat 3.0's training: its reward (conf/env/reward/habitat.yaml) on
# whatever task env= chose, with the project's PPO and network.
defaults:
  - override /env/reward: habitat
algo:
  epochs: 2  # as the screening trained it (the default is Habitat's 1 since)
  entropy_coef: 0.01  # the project's PPO as the screening trained it (the default is Habitat's 1e-4 since)
