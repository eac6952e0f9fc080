# @package _global_
# A quick try: 20,000 frames (about 20 s of training on 2 cores) on the small default task
# (env=train), checkpoints every 10,000, no held-out evaluation. The default run is the
# study's: env=search for 5,120,000 frames.
#   python train.py +exp=traj20 +preset=quick
defaults:
  - override /env: train
total_frames: 20000
checkpoint_every: 10000
eval_every: 0
