# Training config; schema sda.config.TrainConfig (a wrong key or type fails at start).
# Groups: env/, model/, algo/, logger/, and exp/ (one file per stage-1 row of the paper).
defaults:
  - train_schema
  - env: search
  - model: sda
  - algo: ppo
  - logger: offline
  - _self_
# Every default is in the schema's dataclasses (sda/config.py and the section classes it
# names); this file chooses the groups and says only what differs (nothing, here).

hydra:
  job:
    name: train  # the log file: train.log, whichever command started the run
  help:
    app_name: sda-train
    template: |-
      sda-train: train SDA stage 1 (PPO with privileged inputs) or stage 2 (the adapter).
      Also `python train.py` in a checkout and `python -m sda.train`.

      Usage: sda-train [+exp=ROW] [KEY=VALUE ...]          one run
             sda-train -m +sweep=NAME [KEY=VALUE ...]      a sweep (Hydra multirun)

        sda-train +exp=traj20                               stage 1 of SDA (N = 20), the study's task and budget
        sda-train +exp=traj20 +preset=quick                 a 20,000-frame try on the small task
        sda-train +exp=traj20 resume=true hydra.run.dir=RUN continue a stopped run
        sda-train -m +sweep=main_table resume=auto          start or continue every job of a sweep
        sda-train +exp=traj20 stage=2 stage1_checkpoint=RUN the adapter on a stage-1 run
        sda-train +exp=traj20 init_from=RUN +noise=depth    fine-tune with depth noise
        sda-train -m +sweep=main_table                      a paper table x 3 seeds
        sda-train +exp=traj20 device=cuda                   the same run on a GPU

      Config groups (choose one with GROUP=OPTION, or add with +GROUP=OPTION):
      $APP_CONFIG_GROUPS
      Every key, its type and default: sda-train --cfg job
      Hydra's own options: sda-train --hydra-help
      Documentation: docs/ in the repository (mkdocs serve)
