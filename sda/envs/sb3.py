"""Stable-Baselines3 over the batched simulator: ``sb3_vec_env(ID, n_envs)`` is an SB3 ``VecEnv``.

    from sb3_contrib import RecurrentPPO
    from sda.envs.sb3 import sb3_vec_env
    RecurrentPPO("MultiInputLstmPolicy", sb3_vec_env("sda/SocialNavSearch-v0", n_envs=8)).learn(100_000)

SB3 cannot take gymnasium's vector envs, and on the gymnasium env's own observations its
``MultiInputPolicy`` fails: it takes the uint8 ``hit_id`` (1 x 24 x 32) for a picture and
its NatureCNN needs at least 36 x 36. This ``VecEnv`` steps one ``SocialNavVectorEnv``
(one simulator for all ``n_envs``, gymnasium's same-step autoreset, which is SB3's own)
and observes what a deployed SDA policy sees:

* ``depth``: float32 in [0, 1] (metres / ``max_depth``, as the TorchRL stack feeds the
  networks); not uint8, so SB3 flattens it (``FlattenExtractor``) instead of a CNN;
* ``bbox``: the humanoid detector's ``[x1, y1, x2, y2, visible]`` per camera, computed
  from ``hit_id`` as the TorchRL transform computes it (``sda.sim.detector``).

``keys=`` may add the privileged ``hgps``, ``human_pos`` or ``robot_pose`` (for an
oracle). Infos follow SB3: ``terminal_observation`` and ``TimeLimit.truncated`` on the
step that ends an episode, with its ``episode_metrics`` (S, SPS, F, CR, ES, ...).
Needs the ``sb3`` extra: ``pip install 'sda[sb3]'``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sda.envs.vector_env import SocialNavVectorEnv
from sda.sim.detector import BOX_SIZE, target_boxes

try:
    from stable_baselines3.common.vec_env import VecEnv
except ModuleNotFoundError as missing:
    raise ModuleNotFoundError(f"sda.envs.sb3 needs Stable-Baselines3 ({missing.name} is not installed): "
                              "pip install 'sda[sb3]'", name=missing.name) from None

DEPLOYED_KEYS = ("depth", "bbox")  # what a policy without privileged input sees
PRIVILEGED_KEYS = ("hgps", "human_pos", "robot_pose")


def sb3_vec_env(env_id: str = "sda/SocialNavSearch-v0", n_envs: int = 8, keys=DEPLOYED_KEYS, seed: int | None = None,
                **env_kwargs) -> SB3VecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` sub-envs of a registered id (``SimConfig`` keywords
    in ``env_kwargs``), observing ``keys``; ``seed`` seeds sub-env i with ``seed + i``."""
    unknown = sorted(set(keys) - {*DEPLOYED_KEYS, *PRIVILEGED_KEYS})
    if unknown or not keys:
        raise ValueError(f"keys={list(keys)!r}: choose from {[*DEPLOYED_KEYS, *PRIVILEGED_KEYS]} (at least one)")
    vec = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs)
    env = SB3VecEnv(vec, tuple(keys))
    if seed is not None:
        env.seed(seed)
    return env


def info_of(infos: dict, e: int) -> dict:
    """Sub-env ``e``'s entries of gymnasium's vector infos (arrays masked by ``_key``, and
    nested dicts alike): SB3 wants one dict per sub-env."""
    return {k: info_of(v, e) if isinstance(v, dict) else v[e].item() if hasattr(v[e], "item") else v[e]
            for k, v in infos.items() if not k.startswith("_") and infos.get(f"_{k}", np.ones(e + 1, bool))[e]}


class SB3VecEnv(VecEnv):
    """SB3's ``VecEnv`` interface over a ``SocialNavVectorEnv`` (see the module's docstring)."""

    def __init__(self, vec: SocialNavVectorEnv, keys: tuple[str, ...] = DEPLOYED_KEYS):
        self.vec, self.keys = vec, keys
        self.render_mode = None
        cfg = vec.cfg
        cameras = len(cfg.cameras)
        inner = vec.single_observation_space.spaces
        boxes = {"depth": spaces.Box(0.0, 1.0, inner["depth"].shape, np.float32),
                 "bbox": spaces.Box(0.0, 1.0, (cameras, BOX_SIZE), np.float32)}
        observation_space = spaces.Dict({k: boxes.get(k, inner.get(k)) for k in keys})
        super().__init__(vec.num_envs, observation_space, vec.single_action_space)
        self._actions: np.ndarray | None = None

    def _observe(self, obs: dict) -> dict[str, np.ndarray]:
        made = {"depth": lambda: obs["depth"] / np.float32(self.vec.cfg.max_depth),
                "bbox": lambda: target_boxes(obs["hit_id"])}
        return {k: made[k]() if k in made else obs[k] for k in self.keys}

    def reset(self):
        seeds = self._seeds
        seed = seeds[0] if seeds[0] is not None and seeds == [seeds[0] + i for i in range(self.num_envs)] else None
        if seed is None and any(s is not None for s in seeds):
            raise ValueError(f"seed the sub-envs with one number (sub-env i gets seed + i), got {seeds}")
        options = self._options[0] if self._options[0] else None
        obs, infos = self.vec.reset(seed=seed, options=options)
        self.reset_infos = [info_of(infos, e) for e in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return self._observe(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

    def step_wait(self):
        obs, reward, terminated, truncated, infos = self.vec.step(self._actions)
        dones = terminated | truncated
        out = []
        for e in range(self.num_envs):
            info = {"behaviour": int(infos["behaviour"][e])}
            if dones[e]:
                info |= {k: v for k, v in info_of(infos["final_info"], e).items() if k != "behaviour"}
                info["terminal_observation"] = self._observe(infos["final_obs"][e])
                info["TimeLimit.truncated"] = bool(truncated[e] and not terminated[e])
            out.append(info)
        return self._observe(obs), reward.astype(np.float32), dones, out

    def seed(self, seed: int | None = None):
        """Seed sub-env i with ``seed + i`` at the next reset (SB3's convention)."""
        self._seeds = [None if seed is None else seed + e for e in range(self.num_envs)]
        return self._seeds

    def close(self) -> None:
        self.vec.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self, attr_name) if attr_name == "render_mode" else getattr(self.vec, attr_name)
                for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"set_attr({attr_name!r}): the sub-envs share one simulator; build another env instead")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise AttributeError(f"env_method({method_name!r}): the sub-envs share one simulator and have no methods "
                             "of their own")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
