# @package _global_
# The project's recipe: the task, reward, PPO and network as the other groups set them.
