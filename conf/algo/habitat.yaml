# Habitat 3.0's social-navigation PPO (habitat-baselines' social-nav config at habitat-lab
# 8785790b2, which the paper follows): 24 environments x 128 steps per rollout, 1 epoch of 2
# minibatches, lr 2.5e-4, entropy 1e-4, gradient clip 0.2, GAE 0.99 / 0.95, advantages not
# normalised, the clipped value loss (use_clipped_value_loss, clip 0.2); Adam's eps 1e-5 is
# every preset's. Rewards unscaled, as Habitat's PPO sees them: with advantages not
# normalised, the project's 0.1 scale made the advantages ten times smaller and the updates
# shrank with them (docs/results.md, "Screening Habitat's differences").
# Choose it with algo=habitat; its action distribution is model.action_dist=habitat.
num_envs: 24
workers: 1
rollout_steps: 128
epochs: 1
minibatches: 2
lr: 2.5e-4
anneal_lr: false
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
entropy_coef: 1.0e-4
critic_coef: 0.5
normalize_advantage: false
clip_value: 0.2
max_grad_norm: 0.2
reward_scale: 1.0
