# @package _global_
# The study (the paper's main comparison on the calibrated task env=search):
# stage 1 of the Baseline and Baseline + Proximity without privileged input and of SDA
# (trajectory, N = 20, in the robot's frame: traj20_robot, a deviation in the README), three
# training seeds each, 5.12M frames, into results/study/.
#   train:    python train.py -m +sweep=study hydra/launcher=local resume=auto
#             (2 jobs at once, one thread each, seed by seed; stop and start again at will)
#   stage 2:  python train.py -m +sweep=study_stage2
#   evaluate: python -m study.main_table --study search   (100 test episodes per row, then the table)
# Budget (measured here): 850-1,000 frames/s per lane with two lanes of one thread on 2 cores, so
# ~1.5 h per run per lane: the 9 runs ~7 h of the machine; the paper trains 250M frames per run on 4 GPUs.
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
total_frames: 5120000
checkpoint_every: 204800
snapshot_every: 1024000  # weights-only snapshots (checkpoints/snapshots/): the gap along the budget
hydra:
  sweep:
    dir: results/study
    subdir: ${exp_name}_seed${seed}
  sweeper:
    params:
      env: search
      seed: 0,1,2
      +exp: traj20_robot,baseline,proximity
