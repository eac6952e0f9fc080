# Recurrent PPO (see sda/config.py: PPOConfig). 64 sub-envs x 32 steps per batch: twice the
# sub-envs per forward of 32 x 64, the same 2,048 frames (docs/benchmarks.md).
