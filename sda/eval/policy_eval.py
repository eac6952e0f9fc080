"""Evaluate a TorchRL policy (or uniform random actions) on a batched env's episodes."""

from __future__ import annotations

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sda.sim.metrics import METRIC_NAMES


@torch.no_grad()
def finished_episodes(env, policy=None, steps: int = 1000, deterministic: bool = True) -> dict:
    """Run ``steps`` batched steps (random actions when ``policy`` is None); return, for
    every episode that finished, its return and metrics as lists."""
    mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    with set_exploration_type(mode):
        data = env.rollout(steps, policy, break_when_any_done=False)
    done = data["next", "done"].squeeze(-1)
    out = {"return": data["next", "episode_reward"][done].squeeze(-1).tolist()}
    for key in METRIC_NAMES:
        out[key] = data["next", "episode_metrics", key][done].tolist()
    return out
