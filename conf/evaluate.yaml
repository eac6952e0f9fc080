# Evaluation config; schema sda.config.EvalConfig (a wrong key or type fails at start).
defaults:
  - eval_schema
  - _self_

agent: heuristic
episodes: 8
num_envs: 4
env:
  split: test
