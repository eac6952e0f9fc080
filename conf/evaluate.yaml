# Evaluation config; schema sda.config.EvalConfig (a wrong key or type fails at start).
defaults:
  - eval_schema
  - _self_
# Every default is EvalConfig's (sda/config.py): the heuristic expert, 8 test episodes.

hydra:
  job:
    name: evaluate  # the log file: evaluate.log, whichever command started the run
  help:
    app_name: sda-eval
    template: |-
      sda-eval: evaluate an agent on fixed episodes with the paper's metrics.
      Also `python evaluate.py` in a checkout and `python -m sda.eval`.

      Usage: sda-eval [agent=NAME] [checkpoints=[RUN,...]] [KEY=VALUE ...]

        sda-eval                                            heuristic expert, 8 test episodes
        sda-eval agent=random episodes=100 num_envs=10 seeds=[0,1,2]
        sda-eval agent=stage1 checkpoints=[RUN_A,RUN_B] episodes=100   one run per training seed
        sda-eval agent=stage1_zero_z checkpoints=[RUN]      the same network with z = 0
        sda-eval agent=stage2 checkpoints=[S2_RUN] hold_every=2
        sda-eval agent=stage1 checkpoints=[RUN] +noise=depth   with the paper's depth noise
        sda-eval agent=heuristic episodes=10 videos=[3,7]   also top-down GIFs

      Writes episodes.csv and summary.json to the run directory (hydra.run.dir=...).
      Config groups: $APP_CONFIG_GROUPS
      Every key, its type and default: sda-eval --cfg job
