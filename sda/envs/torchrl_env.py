"""TorchRL adapter: a batched ``EnvBase`` over one ``SocialNavSim`` (numpy inside).

Batch size is ``[num_envs]``; ``_reset`` honours the ``"_reset"`` mask so collectors
restart only the sub-envs that finished. At a sub-env's last step the entries under
``"episode_metrics"`` hold its metrics (NaN on every other step; ``episode_id`` is -1
there), and ``"behaviour"`` carries the ground-truth Find/Seek/Follow/Lost label of each
step. ``queue_episodes(ids)`` makes the following resets replay those episodes in order
(for evaluation on fixed episodes); sub-envs reset after the queue ran dry play
``IDLE_EPISODE``, whose results an evaluator drops.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from sda.envs.layout import observation_bounds
from sda.resources import env_preset
from sda.sim.config import SimConfig, make_config
from sda.sim.metrics import BEHAVIOURS, METRIC_NAMES
from sda.sim.simulator import IDLE_EPISODE, SocialNavSim

OBS_KEYS = ("depth", "hit_id", "hgps", "human_pos", "robot_pose", "behaviour")
RECORD_FIELDS = ("scene_index", "start_rules_met", "failure_cause")  # per-episode facts beside the metrics
EPISODE_FIELDS = METRIC_NAMES + RECORD_FIELDS  # float64, under "episode_metrics", NaN except at episode ends


def batched_bounds(low: np.ndarray, high: np.ndarray, batch: torch.Size) -> Bounded:
    """The TorchRL spec of one observation of ``observation_bounds``, for ``batch`` sub-envs."""
    low, high = torch.from_numpy(low), torch.from_numpy(high)
    shape = batch + low.shape
    return Bounded(low.expand(shape), high.expand(shape), shape, dtype=low.dtype)


class SocialNavTorchEnv(EnvBase):
    batch_locked = True

    def __init__(self, cfg: SimConfig, num_envs: int = 1, seed: int = 0, device="cpu"):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.cfg = cfg
        self.sim = SocialNavSim(self.cfg, num_envs=num_envs, seed=seed)
        self._queue: list | None = None
        self.sim_seconds = 0.0  # wall seconds inside the simulator's step and reset (the trainer's phase times)
        self._make_specs()

    def queue_episodes(self, episode_ids):
        """Replay these episode ids, in order, at the following resets."""
        self._queue = [int(i) for i in episode_ids]

    def _make_specs(self):
        cfg, n = self.cfg, self.batch_size
        metrics = Composite({k: Unbounded(n, dtype=torch.float64) for k in EPISODE_FIELDS}, shape=n)
        metrics["episode_id"] = Unbounded(n, dtype=torch.int64)
        self.observation_spec = Composite(
            **{key: batched_bounds(low, high, n) for key, (low, high) in observation_bounds(cfg).items()},
            behaviour=Categorical(len(BEHAVIOURS), n, dtype=torch.int64),
            episode_metrics=metrics,
            shape=n,
        )
        self.action_spec = Bounded(-1.0, 1.0, n + (2,), dtype=torch.float32)
        self.reward_spec = Unbounded(n + (1,), dtype=torch.float32)
        self.done_spec = Composite(
            done=Categorical(2, n + (1,), dtype=torch.bool),
            terminated=Categorical(2, n + (1,), dtype=torch.bool),
            truncated=Categorical(2, n + (1,), dtype=torch.bool),
            shape=n,
        )

    def _to_td(self, obs, terminated, truncated, metrics_for) -> TensorDict:
        n = self.batch_size
        out = {k: torch.from_numpy(np.array(obs[k])) for k in OBS_KEYS}
        metrics = torch.full((n[0], len(EPISODE_FIELDS)), float("nan"), dtype=torch.float64)
        for e in metrics_for:
            metrics[e] = torch.tensor([self.sim.episode_metrics[e][k] for k in EPISODE_FIELDS], dtype=torch.float64)
        out["episode_metrics"] = TensorDict({k: metrics[:, i] for i, k in enumerate(EPISODE_FIELDS)}, batch_size=n)
        ids = torch.full(n, -1, dtype=torch.int64)
        ids[list(metrics_for)] = torch.as_tensor([int(self.sim.episode_id[e]) for e in metrics_for], dtype=torch.int64)
        out["episode_metrics", "episode_id"] = ids
        term = torch.from_numpy(terminated.copy()).reshape(n + (1,))
        trunc = torch.from_numpy(truncated.copy()).reshape(n + (1,))
        out.update(terminated=term, truncated=trunc, done=term | trunc)
        return TensorDict(out, batch_size=n, device=self.device)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        if kwargs:
            raise TypeError(f"unknown reset option(s) {sorted(kwargs)}: this env takes none "
                            "(replay fixed episodes with queue_episodes(ids))")
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(self.batch_size).cpu().numpy()
        ids = None
        if self._queue is not None:
            count = self.batch_size[0] if mask is None else int(np.count_nonzero(mask))
            ids = [self._queue.pop(0) if self._queue else IDLE_EPISODE for _ in range(count)]
        started = time.perf_counter()
        obs = self.sim.reset(mask, episode_ids=ids)
        self.sim_seconds += time.perf_counter() - started
        none = np.zeros(self.batch_size[0], dtype=bool)
        return self._to_td(obs, none, none, [])

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action").detach().cpu().numpy()
        started = time.perf_counter()
        obs, reward, terminated, truncated = self.sim.step(action)
        self.sim_seconds += time.perf_counter() - started
        out = self._to_td(obs, terminated, truncated, np.nonzero(terminated | truncated)[0])
        out.set("reward", torch.from_numpy(reward.copy()).reshape(self.batch_size + (1,)).to(self.device))
        return out

    def _set_seed(self, seed: int | None):
        self.sim.seed(0 if seed is None else int(seed))


def make_torchrl_env(num_envs: int = 1, seed: int = 0, device="cpu", preset: str = "train",
                     **overrides) -> SocialNavTorchEnv:
    """The batched TorchRL env of a task preset (``conf/env/PRESET.yaml``, the Hydra
    ``env=PRESET``: train, search, habitat, easy, orca) with ``SimConfig`` keyword
    overrides on top; code that holds a ``SimConfig`` passes it to ``SocialNavTorchEnv``."""
    settings = env_preset(preset)
    reward = settings.pop("reward", {}) | overrides.pop("reward", {})
    return SocialNavTorchEnv(make_config(**(settings | overrides), reward=reward), num_envs=num_envs, seed=seed,
                             device=device)


def base_env(env) -> SocialNavTorchEnv:
    """The ``SocialNavTorchEnv`` under any transforms."""
    while hasattr(env, "base_env"):
        env = env.base_env
    return env
