hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: /work/runs/screen_habitat
    subdir: ${exp_name}_${hydra:runtime.choices.recipe}_seed${seed}
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: 1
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
      seed: 0,1
      +exp: baseline
      +recipe: sda,habitat_reward,habitat_ppo,habitat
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
    - hydra.launcher.n_jobs=1
    - hydra.sweep.dir=/work/runs/screen_habitat
    - hydra.mode=MULTIRUN
    task:
    - seed=1
    - +exp=baseline
    - +recipe=habitat
    - +sweep=screen_habitat
    - resume=auto
    - threads=1
  job:
    name: train
    chdir: null
    override_dirname: +exp=baseline,+recipe=habitat,+sweep=screen_habitat,resume=auto,seed=1,threads=1
    id: train_7
    num: 7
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
    cwd: /work/bench
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/bench/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/runs/screen_habitat/baseline_habitat_seed1
    choices:
      sweep: screen_habitat
      recipe: habitat
      exp: baseline
      logger: offline
      algo: habitat
      model: sda
      env: search
      env/reward: sda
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
