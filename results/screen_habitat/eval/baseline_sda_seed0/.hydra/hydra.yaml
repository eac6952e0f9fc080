hydra:
  run:
    dir: /work/runs/screen_eval/sda_seed0
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: sda-eval
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: "sda-eval: evaluate an agent on fixed episodes with the paper's metrics.\n\
      Also `python evaluate.py` in a checkout and `python -m sda.eval`.\n\nUsage:\
      \ sda-eval [agent=NAME] [checkpoints=[RUN,...]] [KEY=VALUE ...]\n\n  sda-eval\
      \                                            heuristic expert, 8 test episodes\n\
      \  sda-eval agent=random episodes=100 num_envs=10 seeds=[0,1,2]\n  sda-eval\
      \ agent=stage1 checkpoints=[RUN_A,RUN_B] episodes=100   one run per training\
      \ seed\n  sda-eval agent=stage1_zero_z checkpoints=[RUN]      the same network\
      \ with z = 0\n  sda-eval agent=stage2 checkpoints=[S2_RUN] hold_every=2\n  sda-eval\
      \ agent=stage1 checkpoints=[RUN] +noise=depth   with the paper's depth noise\n\
      \  sda-eval agent=heuristic episodes=10 videos=[3,7]   also top-down GIFs\n\n\
      Writes episodes.csv and summary.json to the run directory (hydra.run.dir=...).\n\
      Config groups: $APP_CONFIG_GROUPS\nEvery key, its type and default: sda-eval\
      \ --cfg job"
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
  mode: RUN
  searchpath: []
  callbacks: {}
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.run.dir=/work/runs/screen_eval/sda_seed0
    - hydra.mode=RUN
    task:
    - agent=stage1
    - checkpoints=[/work/runs/screen_habitat/baseline_sda_seed0]
    - +env=search
    - env.split=test
    - episodes=100
    - num_envs=10
    - progress=false
    - threads=1
  job:
    name: evaluate
    chdir: null
    override_dirname: +env=search,agent=stage1,checkpoints=[/work/runs/screen_habitat/baseline_sda_seed0],env.split=test,episodes=100,num_envs=10,progress=false,threads=1
    id: ???
    num: ???
    config_name: evaluate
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
    output_dir: /work/runs/screen_eval/sda_seed0
    choices:
      env: search
      env/reward: sda
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
