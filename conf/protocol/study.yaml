# @package _global_
# The study's evaluation protocol: the calibrated task's test split, 10 sub-envs at once,
# no progress bar; the episode count is the caller's (the study and the paper tables: 100).
#   python evaluate.py agent=stage1 checkpoints=[RUN] +protocol=study episodes=100
defaults:
  - /env: search
env:
  split: test
num_envs: 10
progress: false
