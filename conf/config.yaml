# Top-level config; its schema is sda.config.MainConfig (a wrong key or type fails at start).
defaults:
  - main_schema
  - _self_

agent: heuristic
episodes: 8
num_envs: 4
seed: 0
env:
  split: test
