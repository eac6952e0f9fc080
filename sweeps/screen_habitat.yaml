# @package _global_
# Which of Habitat's differences lets a policy without privileged input follow? The
# Baseline (+exp=baseline) under four recipes (conf/recipe/: the project's, Habitat's
# reward alone, Habitat's PPO alone, Habitat's whole training), two seeds, 2,048,000 frames
# each, with a 32-episode held-out
# evaluation every 409,600 frames for the curves. The task is env=search (this file's
# default), except where the recipe names its own (recipe=habitat: env=habitat); the batch
# shape and network are each recipe's (algo=habitat: 24 x 128; ours: 64 x 32, 4/8 channels).
#   train:    python train.py -m +sweep=screen_habitat hydra/launcher=local resume=auto threads=1
#   evaluate: python evaluate.py agent=stage1 checkpoints=[RUN] +env=search env.split=test episodes=100
defaults:
  - override /env: search
total_frames: 2048000
checkpoint_every: 204800
eval_every: 409600
eval_episodes: 32
algo:
  reward_scale: 0.1  # the scale the screening trained with (algo=habitat's is Habitat's 1.0 since)
logger:
  backends: [csv]
  progress: false
hydra:
  sweep:
    dir: results/screen_habitat
    subdir: ${exp_name}_${hydra:runtime.choices.recipe}_seed${seed}
  sweeper:
    params:
      seed: 0,1
      +exp: baseline
      +recipe: sda,habitat_reward,habitat_ppo,habitat
