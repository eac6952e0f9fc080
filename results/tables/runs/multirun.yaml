hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_seed${seed}
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: 2
    backend: null
    prefer: processes
    require: null
    verbose: 0
    timeout: null
    pre_dispatch: 2*n_jobs
    batch_size: auto
    temp_folder: null
    max_nbytes: null
    mmap_mode: r
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params:
      env: search
      +exp: traj1_robot,traj5_robot,traj50_robot,traj20_robot_transformer,traj20_robot
      seed: '0'
  help:
    app_name: sda-train
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: "sda-train: train SDA stage 1 (PPO with privileged inputs) or stage\
      \ 2 (the adapter).\nAlso `python train.py` in a checkout and `python -m sda.train`.\n\
      \nUsage: sda-train [+exp=ROW] [KEY=VALUE ...]          one run\n       sda-train\
      \ -m +sweep=NAME [KEY=VALUE ...]      a sweep (Hydra multirun)\n\n  sda-train\
      \ +exp=traj20                               stage 1 of SDA (trajectory N = 20)\n\
      \  sda-train +exp=traj20 env=search total_frames=5120000\n  sda-train +exp=traj20\
      \ resume=true hydra.run.dir=RUN continue a stopped run\n  sda-train -m +sweep=main_table\
      \ resume=auto          start or continue every job of a sweep\n  sda-train +exp=traj20\
      \ stage=2 stage1_checkpoint=RUN the adapter on a stage-1 run\n  sda-train +exp=traj20\
      \ init_from=RUN +noise=depth    fine-tune with depth noise\n  sda-train -m +sweep=main_table\
      \                      a paper table x 3 seeds\n  sda-train +exp=traj20 device=cuda\
      \                   the same run on a GPU\n\nConfig groups (choose one with\
      \ GROUP=OPTION, or add with +GROUP=OPTION):\n$APP_CONFIG_GROUPS\nEvery key,\
      \ its type and default: sda-train --cfg job\nHydra's own options: sda-train\
      \ --hydra-help\nDocumentation: docs/ in the repository (mkdocs serve)"
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: MULTIRUN
  searchpath: []
  callbacks: {}
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra/launcher=local
    - hydra.mode=MULTIRUN
    task:
    - +sweep=table_traj
    - resume=auto
    - threads=1
    - +exp=traj20_robot_transformer,traj20_robot
    - seed=2
  job:
    name: train
    chdir: null
    override_dirname: +exp=traj20_robot_transformer,traj20_robot,+sweep=table_traj,resume=auto,seed=2,threads=1
    id: ???
    num: ???
    config_name: config
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys: []
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/main
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/main/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: ???
    choices:
      sweep: table_traj
      logger: offline
      algo: ppo
      model: sda
      env: train
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: local
      hydra/output: default
  verbose: false
exp_name: default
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
  - 8.0
  - 12.0
  scene_depth:
  - 6.0
  - 10.0
  scene_rooms:
  - 3
  - 6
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
  min_start_distance: 3.0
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
  traj_frame: world
  traj_window: previous
  action_history: 0
  depth_noise: 0.0
  bbox_noise: 0.0
  action_noise: 0.0
  noise_seed: 0
  normalize_depth: true
model:
  privileged: traj
  traj_encoder: mlp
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
