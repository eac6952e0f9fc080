# @package _global_
# The paper's noise table, the Baseline: its study run (results/study/baseline_seed0, 5.12M
# frames on env=search) fine-tuned 1.024M frames more with each noise type (conf/noise/),
# with the study's batch shape and CNN. SDA's rows: +sweep=table_noise_sda.
#   train:    python train.py -m +sweep=table_noise_baseline resume=auto
#   evaluate: python -m study.paper_tables evaluate --tables noise
# Budget: 1.024M frames per noise type, ~20 min each at ~900 frames/s (one thread on an AMD EPYC).
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
stage: 1
init_from: results/study/baseline_seed${seed}
total_frames: 1024000
checkpoint_every: 102400
hydra:
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_stage1_${hydra:runtime.choices.noise}_seed${seed}
  sweeper:
    params:
      env: search
      +exp: baseline
      +noise: depth,bbox,actuators,all
      seed: 0
