# @package _global_
# Habitat 3.0's training as far as this simulator goes: its task and reward (env=habitat),
# its PPO and action distribution, and its detector channel (a filled-box image stacked
# with the depth), on the project's network size.
defaults:
  - override /env: habitat
  - override /algo: habitat
model:
  action_dist: habitat
  detector: box_image
