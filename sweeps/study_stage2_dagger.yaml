# @package _global_
# Stage 2 of the study with two changes to the paper's recipe (a diagnosis row, after
# the main sweeps, on each traj20_robot seed): on
# env=search the paper's stage 2 (sweeps/study_stage2.yaml) finds but never follows
# (seed 0: S 0.44, F 0.01 against stage 1's 0.74 / 0.36), because
#   * with z_hat the robot almost never reaches following, so psi hardly sees those states
#     (1.2 % of its steps, against 25 % with the true z): half the sub-envs act with the
#     true z (stage2.expert_share, DAgger's mixture);
#   * the MSE is ruled by the far humanoid's large latents (|z| ~ 20 finding, ~ 2 following):
#     stage2.loss=relative weighs each step's error by its |z|^2.
#   train:    python train.py -m +sweep=study_stage2_dagger resume=auto  (after the main sweeps)
#   evaluate: python -m study.main_table --study search   (row "SDA S2, DAgger mix + relative")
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
hydra:
  sweep:
    dir: results/study
    subdir: ${exp_name}_stage2_dagger_seed${seed}
  sweeper:
    params:
      env: search
      seed: 0,1,2
      +exp: traj20_robot
