"""The simulator's observations, described once: each key's bounds, shape and dtype, from
which the gymnasium spaces (``gym_env.observation_space``) and the TorchRL specs
(``torchrl_env.SocialNavTorchEnv``) are both built."""

from __future__ import annotations

import numpy as np

WORLD_LIMIT = 100.0  # metres; every scene lies well inside


def observation_bounds(cfg) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Observation key -> (low, high), arrays of that observation's shape and dtype: depth
    in metres up to ``max_depth``, the hit id per pixel, the humanoid's (distance, bearing)
    in metres and radians, its position and the robot's pose in the world frame."""
    image = (len(cfg.cameras), cfg.depth_height, cfg.depth_width)
    pi, lim = np.pi, WORLD_LIMIT
    f32 = np.float32
    return {
        "depth": (np.zeros(image, f32), np.full(image, cfg.max_depth, f32)),
        "hit_id": (np.zeros(image, np.uint8), np.full(image, 255, np.uint8)),
        "hgps": (np.array([0.0, -pi], f32), np.array([lim, pi], f32)),
        "human_pos": (np.full(2, -lim, f32), np.full(2, lim, f32)),
        "robot_pose": (np.array([-lim, -lim, -pi], f32), np.array([lim, lim, pi], f32)),
    }
