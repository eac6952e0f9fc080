# A small, easy setting for smoke tests and learning checks: one scene, a humanoid that
# mostly stands still, starts 1.5-4 m away and may be in view, short episodes.
defaults:
  - train
  - _self_
split: train
num_scenes: 1
human_speed: 0.3
pause_prob: 1.0
pause_min_steps: 60
pause_max_steps: 120
min_start_distance: 1.5
max_start_distance: 4.0
start_hidden: false
max_steps: 128
