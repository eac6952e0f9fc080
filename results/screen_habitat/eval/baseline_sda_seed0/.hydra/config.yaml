env:
  split: test
  num_scenes: 0
  scene_width:
  - 18.0
  - 26.0
  scene_depth:
  - 14.0
  - 20.0
  scene_rooms:
  - 8
  - 14
  n_humans: 1
  speed_mode: constant
  human_speed: 1.0
  pause_prob: 0.5
  pause_min_steps: 25
  pause_max_steps: 75
  random_speed_change_prob: 0.02
  waypoint_radius: 0.0
  human_avoidance: none
  orca_time_horizon: 2.0
  orca_obstacle_horizon: 1.0
  orca_neighbor_distance: 3.0
  max_lin_vel: 1.5
  max_ang_vel: 2.0
  max_steps: 1500
  cameras:
  - arm
  depth_width: 32
  depth_height: 24
  hfov_deg: 90.0
  max_depth: 10.0
  depth_engine: columns
  found_distance: geodesic
  follow_min: 1.0
  follow_max: 2.0
  facing_cos: 0.5
  backup_yield_distance: 1.5
  yield_speed: 0.1
  success_follow_steps: 400
  min_start_distance: 10.0
  max_start_distance: 0.0
  start_distance: geodesic
  start_hidden: true
  detect_min_pixels: 1
  scene_cache: 256
  reward:
    follow: 1.0
    approach: 1.0
    facing: 0.1
    facing_distance: 3.0
    collision: 10.0
    needless_backup: 0.1
    slack: 0.0
    success: 0.0
    end_on_success: false
    distance: euclidean
transforms:
  depth_noise: null
  bbox_noise: null
  action_noise: null
  noise_seed: null
agent: stage1
checkpoints:
- /work/runs/screen_habitat/baseline_sda_seed0
seeds:
- 0
episodes: 100
num_envs: 10
hold_every: 0
videos: []
progress: false
threads: 1
