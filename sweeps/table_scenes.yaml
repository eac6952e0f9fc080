# @package _global_
# Scene repetition: does the paper's world-frame trajectory help when the apartments repeat?
# Habitat's robot gets no localisation of itself, so a trajectory in world coordinates can
# only be read against a map the policy has learnt: HSSD has 211 scenes, our train split
# 1,000 apartments. Stage 1 of the paper-frame SDA (traj20) and of the Baseline on the first
# 20 training apartments of env=search (env.num_scenes=20), the study's batch shape, CNN and
# budget (5.12M frames), seed 0. The study's traj20_seed0 is the same run on all 1,000.
#   train:    python train.py -m +sweep=table_scenes hydra/launcher=local resume=auto
#   evaluate: python -m study.paper_tables evaluate --tables scenes
#             (new episodes in those 20 apartments, and the test split; z and z = 0)
# Budget: 5.12M frames per run, ~65-95 min each at 900-1,400 frames/s (one thread on an AMD EPYC).
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
total_frames: 5120000
checkpoint_every: 204800
snapshot_every: 1024000
env:
  num_scenes: 20
hydra:
  sweep:
    dir: results/tables/runs
    subdir: ${exp_name}_scenes20_seed${seed}
  sweeper:
    params:
      env: search
      +exp: traj20,baseline
      seed: 0
