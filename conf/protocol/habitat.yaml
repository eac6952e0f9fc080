# @package _global_
# The evaluation protocol of the main comparison on Habitat's task (sweeps/habitat_main*.yaml):
# env=habitat's test split, 10 sub-envs at once, no progress bar; the episode count is the
# caller's (the comparison: 100).
#   python evaluate.py agent=stage1 checkpoints=[RUN] +protocol=habitat episodes=100
defaults:
  - /env: habitat
env:
  split: test
num_envs: 10
progress: false
