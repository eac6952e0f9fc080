"""Gymnasium adapter: one episode at a time, over a one-env ``SocialNavSim``.

Registered as ``sda/SocialNav-v0`` on ``import sda``; keyword arguments are the fields
of ``SimConfig`` (``split``, ``cameras``, ``n_humans``, ``speed_mode``, ...), or
``config=`` a whole ``SimConfig``.
``reset(options={"episode_id": i})`` replays a fixed episode.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sda.sim.config import SimConfig, make_config
from sda.sim.simulator import SocialNavSim, non_negative_ints

ENV_ID = "sda/SocialNav-v0"
WORLD_LIMIT = 100.0  # metres; every scene lies well inside


def observation_space(cfg) -> spaces.Dict:
    k, h, w = len(cfg.cameras), cfg.depth_height, cfg.depth_width
    pi = np.float32(np.pi)
    return spaces.Dict({
        "depth": spaces.Box(0.0, cfg.max_depth, (k, h, w), np.float32),
        "hit_id": spaces.Box(0, 255, (k, h, w), np.uint8),
        "hgps": spaces.Box(np.array([0.0, -pi], np.float32), np.array([WORLD_LIMIT, pi], np.float32)),
        "human_pos": spaces.Box(-WORLD_LIMIT, WORLD_LIMIT, (2,), np.float32),
        "robot_pose": spaces.Box(np.array([-WORLD_LIMIT, -WORLD_LIMIT, -pi], np.float32),
                                 np.array([WORLD_LIMIT, WORLD_LIMIT, pi], np.float32)),
    })


class SocialNavEnv(gym.Env):
    """Find the walking humanoid and follow it at 1-2 m while facing it.

    Action: (linear, angular) velocity in [-1, 1], scaled by ``max_lin_vel`` and
    ``max_ang_vel``; finite values outside are clipped, NaN or inf raise ValueError.
    ``info["behaviour"]`` is the step's ground-truth label (Find/Seek/Follow/Lost index);
    on the last step ``info["episode_metrics"]`` holds the episode's metrics.
    """

    metadata = {"render_modes": []}

    def __init__(self, config: SimConfig | None = None, **overrides):
        if config is not None and overrides:
            raise TypeError(f"give either config= or SimConfig keywords, not both (got {sorted(overrides)})")
        self.cfg = config if config is not None else make_config(**overrides)
        self.sim = SocialNavSim(self.cfg, num_envs=1)
        self.observation_space = observation_space(self.cfg)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def _obs(self, obs):
        return {k: obs[k][0].copy() for k in self.observation_space.spaces}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = dict(options or {})
        episode_id = options.pop("episode_id", None)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}; known: ['episode_id']")
        if episode_id is None:
            episode_id = int(self.np_random.integers(2**31))
        if np.ndim(episode_id) != 0:
            raise ValueError(f"reset option episode_id={episode_id!r} is invalid: one episode id (an integer) "
                             "for this single env")
        obs = self.sim.reset(episode_ids=[non_negative_ints([episode_id], "reset option episode_id")[0]])
        return self._obs(obs), {"behaviour": int(obs["behaviour"][0]), "episode_id": int(self.sim.episode_id[0])}

    def step(self, action):
        action = np.asarray(action)
        if action.shape != (2,):
            raise ValueError(f"action must have shape (2,) (linear, angular velocity), got {action.shape}")
        obs, reward, terminated, truncated = self.sim.step(action[None])
        info = {"behaviour": int(obs["behaviour"][0])}
        if terminated[0] or truncated[0]:
            info["episode_metrics"] = dict(self.sim.episode_metrics[0])
        return self._obs(obs), float(reward[0]), bool(terminated[0]), bool(truncated[0]), info


def register_envs():
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="sda.envs.gym_env:SocialNavEnv",
                     max_episode_steps=None, disable_env_checker=False)
