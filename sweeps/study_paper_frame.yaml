# @package _global_
# The diagnosis row of the study: SDA stage 1 with the paper's world-frame
# trajectory ("traj20"), one training seed, the same budget and task as sweeps/study.yaml,
# into results/study/traj20_seed0. It shows whether the paper's input is used at all here.
#   train:    python train.py -m +sweep=study_paper_frame resume=auto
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
      seed: 0
      +exp: traj20
