# @package _global_
# Stage 2 of the study, the DAgger-mix recipe (sweeps/study_stage2_dagger.yaml) with the
# detector boxes in psi's history too (a diagnosis row, seeds 0-2). Why, measured with
# `python -m sda.eval.latent` on traj20_robot seed 0 (README, Results): the stage-1 z is a
# linear code of where the humanoid is (held-out R^2 1.00), stage 2's z_hat is not (R^2
# about 0), and on the steps the humanoid is followed (in view) the frozen stage-1
# perception features psi reads hold its position far worse than the raw boxes do. So psi
# also reads each step's boxes (stage2.history_inputs). Seed 0, 100 test episodes, paired
# against the DAgger-mix row: F 0.18 vs 0.09 (p 0.004), CR 0.04 vs 0.13 (p 0.02), ES 0.24 vs
# 0.14 (p 0.06), S 0.48 vs 0.40 (p 0.2); results/study/stage2_boxes_seed0.md.
#   train:    python train.py -m +sweep=study_stage2_boxes resume=auto  (after the main sweeps)
#   evaluate: python -m study.main_table --study search   (row "SDA S2, DAgger mix + relative + boxes")
defaults:
  - /preset/study  # the study's batch shape, CNN, entropy and logger (conf/preset/study.yaml)
  - _self_
stage: 2
stage1_checkpoint: results/study/${exp_name}_seed${seed}
total_frames: 1024000
checkpoint_every: 102400
stage2:
  loss: relative
  expert_share: 0.5
  history_inputs: [perception, bbox]
hydra:
  sweep:
    dir: results/study
    subdir: ${exp_name}_stage2_boxes_seed${seed}
  sweeper:
    params:
      env: search
      seed: 0,1,2
      +exp: traj20_robot
