exp_name: traj20_robot_transformer
stage: 1
stage1_checkpoint: ''
init_from: ''
total_frames: 1024000
checkpoint_every: 102400
eval_every: 409600
eval_episodes: 8
eval_video_steps: 250
snapshot_every: 0
resume: auto
seed: 2
device: cpu
threads: 1
env:
  split: train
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
transforms:
  detector_mask: false
  traj_length: 20
  traj_frame: robot
  traj_window: previous
  action_history: 0
  depth_noise: 0.0
  bbox_noise: 0.0
  action_noise: 0.0
  noise_seed: 0
  normalize_depth: true
model:
  privileged: traj
  traj_encoder: transformer
  latent_dim: 128
  traj_hidden: 256
  perception: small
  cnn_channels: 8
  perception_dim: 128
  cnn_precision: float32
  core: lstm
  hidden_size: 256
  core_layers: 1
  proximity: false
  proximity_coef: 0.1
algo:
  num_envs: 32
  workers: 1
  collector: sync
  launcher: mp
  slurm: {}
  rollout_steps: 64
  epochs: 2
  minibatches: 2
  lr: 0.00025
  anneal_lr: false
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  entropy_coef: 0.01
  critic_coef: 0.5
  max_grad_norm: 0.5
  reward_scale: 0.1
stage2:
  history: 20
  history_inputs:
  - perception
  width: 128
  depth: 2
  adapter_precision: auto
  act_with: z_hat
  hold_every: 1
  num_envs: 64
  rollout_steps: 32
  buffer_size: 50000
  batch_size: 512
  updates_per_batch: 8
  lr: 0.001
  loss: mse
  expert_share: 0.0
  heldout_steps: 128
  heldout_envs: 32
logger:
  backends:
  - csv
  project: sda
  wandb_mode: offline
  progress: false
