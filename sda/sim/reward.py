"""Per-step social-navigation reward: Habitat 3.0's ``SocialNavReward`` and the slack
and success terms its ``RLTaskEnv.get_reward`` adds (habitat-lab 8785790b2,
``habitat/tasks/rearrange/social_nav/social_nav_sensors.py`` and
``habitat/core/environments.py``).

Terms (weights in ``RewardConfig``), with d the robot-humanoid distance:

* follow: +``follow`` while follow_min <= d <= follow_max (the task's target band);
* approach: outside the band, reward progress toward it: ``approach * (d_prev - d)``
  when too far (shaped for finding), ``approach * (d - d_prev)`` when too close;
* facing: ``facing * cos(angle to humanoid)`` while d < ``facing_distance``, so the
  robot learns to look at the person it follows;
* collision: -``collision`` on the step that touches a humanoid (the episode ends);
* needless backup: -``needless_backup * |v|`` for backward speed v while farther than
  follow_max, where backing away from the person is never needed (not Habitat's);
* slack: -``slack`` on every step;
* success: +``success`` on every step once the episode has succeeded (its found steps
  reached ``success_follow_steps``, Habitat's ``nav_seek_success``).

d is Euclidean, or (``distance="geodesic"``, Habitat's ``use_geo_distance``) geodesic
within the reach where the band and the facing term are decided
(``SocialNavSim._reward_distance``).
"""

from __future__ import annotations

import numpy as np

from sda.sim.geometry import in_band


def social_nav_reward(cfg, distance, prev_distance, cos_facing, forward_speed, collided, succeeded):
    r = cfg.reward
    band = in_band(distance, cfg)
    too_far = distance > cfg.follow_max
    progress = np.where(too_far, prev_distance - distance, distance - prev_distance)
    reward = np.where(band, r.follow, r.approach * progress)
    reward = reward + np.where(distance < r.facing_distance, r.facing * cos_facing, 0.0)
    reward = reward - r.needless_backup * np.where(too_far, np.maximum(-forward_speed, 0.0), 0.0)
    reward = reward - r.collision * collided - r.slack + r.success * succeeded
    return reward.astype(np.float32)
