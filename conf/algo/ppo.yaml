# Recurrent PPO (see sda/train/config.py).
num_envs: 32
workers: 1
rollout_steps: 64
epochs: 2
minibatches: 2
lr: 2.5e-4
