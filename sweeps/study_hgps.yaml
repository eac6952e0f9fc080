# @package _global_
# The study's optional row: the Baseline
# given the humanoid's GPS (privileged, the paper's Table 1 "Baseline, GT hGPS" row), three
# training seeds, the same budget and task as sweeps/study.yaml, into results/study/.
#   train:    python train.py -m +sweep=study_hgps resume=auto   (after the other rows)
total_frames: 5120000
checkpoint_every: 204800
snapshot_every: 1024000
# The batch shape and CNN the study trained with (the defaults before they became
# 64 sub-envs x 32 steps and 4/8 channels): its runs resume and feed stage 2 unchanged.
algo:
  entropy_coef: 0.01  # what these runs trained with (the default became Habitat's 1e-4 after)
  num_envs: 32
  rollout_steps: 64
model:
  cnn_channels: 8
  cnn_precision: float32
logger:
  backends: [csv]
  progress: false
hydra:
  sweep:
    dir: results/study
    subdir: ${exp_name}_seed${seed}
  sweeper:
    params:
      env: search
      seed: 0,1,2
      +exp: baseline_hgps
