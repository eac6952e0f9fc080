# @package _global_
# One factor of Habitat 3.0's training: its PPO (conf/algo/habitat.yaml) and its action
# distribution (model.action_dist=habitat), on the project's task, reward and network.
defaults:
  - override /algo: habitat
model:
  action_dist: habitat
