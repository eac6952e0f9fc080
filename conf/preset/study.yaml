# @package _global_
# The shape every committed run of the study and the paper tables trained with (before the
# defaults became 64 sub-envs x 32 steps, 4/8 channels, Habitat's entropy 1e-4, one PPO
# epoch and 4 adapter updates a batch), so their runs resume, feed stage 2 and re-run
# unchanged. The sweeps name it in their defaults; a new experiment leaves it out and trains
# with the defaults.
algo:
  entropy_coef: 0.01
  epochs: 2
  num_envs: 32
  rollout_steps: 64
stage2:
  updates_per_batch: 8
model:
  cnn_channels: 8
  cnn_precision: float32
logger:
  backends: [csv]
  progress: false
