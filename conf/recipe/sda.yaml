# @package _global_
# The study's recipe: the task, reward, PPO and network as the other groups set them, with
# the entropy bonus and the PPO epochs the study trained with.
algo:
  epochs: 2  # the study's (the default is Habitat's 1 since)
  entropy_coef: 0.01  # the study's (the default is Habitat's 1e-4 since the screening)
