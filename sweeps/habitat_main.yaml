# @package _global_
# The main comparison on Habitat's task with the recipe under which the Baseline learns to
# follow (conf/recipe/habitat_task.yaml): stage 1 of the Baseline and Baseline + Proximity
# without privileged input and of SDA (traj20_robot), three seeds, 10.24M frames each, a
# weights-only snapshot and a 32-episode held-out evaluation every 1.024M frames.
#   train:    python train.py -m +sweep=habitat_main hydra/launcher=local resume=auto threads=1
#   evaluate: python evaluate.py agent=stage1 checkpoints=[RUN_seed0,RUN_seed1,RUN_seed2]
#             +env=habitat env.split=test episodes=100 num_envs=10
total_frames: 10240000
checkpoint_every: 204800
snapshot_every: 1024000
eval_every: 1024000
eval_episodes: 32
eval_video_steps: 0
logger:
  backends: [csv]
  progress: false
hydra:
  sweep:
    dir: results/habitat_main
    subdir: ${exp_name}_seed${seed}
  sweeper:
    params:
      seed: 0,1,2
      +exp: baseline,proximity,traj20_robot
      +recipe: habitat_task
