"""Gymnasium ``VectorEnv`` over one batched ``SocialNavSim``: N sub-envs stepped together.

``gym.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point")`` returns it for
every registered id. It is the same task as ``SyncVectorEnv`` over N ``SocialNavEnv`` (the
same episodes for the same seeds, the same observations, rewards and infos: a test checks
it with gymnasium's ``check_environments_match``), but one simulator steps all N at once
instead of N simulators in turn.

Autoreset is gymnasium's ``SAME_STEP`` mode (the batched simulator cannot step a finished
sub-env, so it restarts it at once): the step that ends an episode returns the new
episode's first observation, with the last one in ``info["final_obs"]`` and that step's
info (``episode_metrics`` included) in ``info["final_info"]``, masked by
``info["_final_obs"]``. That is what CleanRL's PPO loop (``next_done`` from
``terminations | truncations``) expects. ``render_mode`` is not offered: render one
``SocialNavEnv`` for videos.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from sda.envs.gym_env import observation_space
from sda.sim.config import SimConfig, make_config
from sda.sim.simulator import SocialNavSim, non_negative_ints
from sda.sim.world import DT


class SocialNavVectorEnv(VectorEnv):
    """``num_envs`` sub-envs of one task; keyword arguments as for ``SocialNavEnv``.

    ``max_episode_steps`` (what ``make_vec`` passes from the id's spec) truncates an
    episode the way gymnasium's ``TimeLimit`` does for the single env; the simulator also
    truncates at its own ``max_steps``. ``reset(options={"episode_id": ids})`` replays
    fixed episodes, one id per sub-env.
    """

    metadata = {"render_modes": [], "render_fps": round(1 / DT), "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, config: SimConfig | None = None, max_episode_steps: int | None = None,
                 render_mode: str | None = None, **overrides):
        if config is not None and overrides:
            raise TypeError(f"give either config= or SimConfig keywords, not both (got {sorted(overrides)})")
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: the vector env does not render; "
                             "render one gym.make(...) env instead")
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        self.cfg = config if config is not None else make_config(**overrides)
        self.num_envs = num_envs
        self.sim = SocialNavSim(self.cfg, num_envs=num_envs)
        self.max_episode_steps = max_episode_steps
        self.render_mode = None
        self.single_observation_space = observation_space(self.cfg)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs = [np.random.default_rng() for _ in range(num_envs)]
        self._started = False

    def _episode_ids(self, seed, options) -> list[int]:
        """One episode id per sub-env: given, or drawn as ``SocialNavEnv.reset`` draws it
        (sub-env i seeded with ``seed + i``, as ``SyncVectorEnv`` seeds its envs)."""
        options = dict(options or {})
        given = options.pop("episode_id", None)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}; known: ['episode_id']")
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if np.ndim(seed) == 0 else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} sub-envs")
            self._rngs = [np.random.default_rng(s) for s in seeds]
        if given is None:
            return [int(rng.integers(2**31)) for rng in self._rngs]
        ids = np.atleast_1d(np.asarray(given))
        if ids.shape != (self.num_envs,):
            raise ValueError(f"reset option episode_id needs one id per sub-env ({self.num_envs}), "
                             f"got {given!r}")
        return non_negative_ints(ids, "reset option episode_id").tolist()

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed if np.ndim(seed) == 0 else None)
        obs = self.sim.reset(episode_ids=self._episode_ids(seed, options))
        self._started = True
        infos: dict = {}
        for e in range(self.num_envs):
            infos = self._add_info(infos, {"behaviour": int(obs["behaviour"][e]),
                                           "episode_id": int(self.sim.episode_id[e])}, e)
        return self._observations(obs), infos

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2) (linear, angular velocity per "
                             f"sub-env), got {actions.shape}")
        obs, reward, terminated, truncated = self.sim.step(actions)
        terminated, truncated, reward = terminated.copy(), truncated.copy(), reward.astype(np.float64)
        if self.max_episode_steps is not None:
            truncated |= ~terminated & (self.sim.steps >= self.max_episode_steps)
        ended = terminated | truncated
        step_infos = []
        for e in range(self.num_envs):
            info = {"behaviour": int(obs["behaviour"][e])}
            if self.sim.episode_metrics[e] is not None and (terminated[e] or truncated[e]):
                info["episode_metrics"] = dict(self.sim.episode_metrics[e])
            step_infos.append(info)
        observations = self._observations(obs)
        infos: dict = {}
        if ended.any():
            final = self._observations(obs)
            obs = self.sim.reset(mask=ended, episode_ids=[int(self._rngs[e].integers(2**31))
                                                          for e in np.nonzero(ended)[0]])
            observations = self._observations(obs)
            for e in np.nonzero(ended)[0]:
                final_obs = {k: v[e] for k, v in final.items()}
                infos = self._add_info(infos, {"final_obs": final_obs, "final_info": step_infos[e]}, e)
                step_infos[e] = {"behaviour": int(obs["behaviour"][e]), "episode_id": int(self.sim.episode_id[e])}
        for e, info in enumerate(step_infos):
            infos = self._add_info(infos, info, e)
        return observations, reward, terminated, truncated, infos

    def _observations(self, obs) -> dict:
        """Copies (the simulator reuses its buffers) of the keys of the observation space."""
        return {k: obs[k].copy() for k in self.single_observation_space.spaces}
