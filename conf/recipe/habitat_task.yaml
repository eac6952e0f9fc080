# @package _global_
# Habitat 3.0's task as far as this simulator goes (env=habitat: its start rule, humanoid,
# robot speed and reward), its action distribution and its detector channel (a filled-box
# image stacked with the depth), trained with the project's PPO (normalised advantages,
# 2 epochs, 64 sub-envs x 32 steps). The first recipe under which the Baseline, without
# privileged input, learned to follow here (docs/results.md); the same run as
# +recipe=habitat algo=ppo algo.epochs=2.
defaults:
  - override /env: habitat
model:
  action_dist: habitat
  detector: box_image
algo:
  epochs: 2  # as the main comparison trained (the default is Habitat's 1 since)
