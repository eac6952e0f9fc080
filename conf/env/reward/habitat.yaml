# Habitat 3.0's social-navigation reward as its training command sets it (habitat-baselines
# README at habitat-lab 8785790b2; SocialNavReward in habitat/tasks/rearrange/social_nav/
# social_nav_sensors.py, RLTaskEnv.get_reward in habitat/core/environments.py).
# Composes with any task: env=search env/reward=habitat.
follow: 2.0  # safe_dis_reward 2.0 x toward_human_reward 1.0
needless_backup: 0.0  # not a Habitat term
facing: 3.0  # facing_human_reward=3.0, while facing_human_dis=3.0 (the default facing_distance)
collision: 1.0  # collide_penalty (its default), the episode ends
slack: 0.1  # slack_reward=-0.1
success: 10.0  # success_reward=10.0 on each step of nav_seek_success (400 found steps)
end_on_success: true  # end_on_success=True in training; evaluation plays on (its eval command: False)
distance: geodesic  # use_geo_distance=True
