# The study's reward: RewardConfig's defaults (sda/sim/config.py), nothing restated.
