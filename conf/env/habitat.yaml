# Habitat 3.0's social-navigation task, as far as this simulator goes, on the search
# apartments (env=search): its reward (env/reward=habitat), its start rule (the agents more
# than 5 m apart, straight-line, no line-of-sight rule: min_distance_start_agents in
# hssd_spot_human_social_nav.yaml), a humanoid that walks to random goals without pauses
# (OracleNavRandCoordAction), and its robot command scale (the training command's
# longitudinal_lin_speed=10 and ang_speed=10 at ctrl_freq 120: at most 1/12 m and 1/12 rad
# per step, here per 0.04 s step). docs/deviations.md lists what still differs.
defaults:
  - search
  - override reward: habitat
  - _self_
min_start_distance: 5.0
start_distance: euclidean
start_hidden: false
pause_prob: 0.0
max_lin_vel: 2.0833  # m/s: 1/12 m per 0.04 s step
max_ang_vel: 2.0833  # rad/s: 1/12 rad per step
