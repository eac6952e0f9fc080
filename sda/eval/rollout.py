"""Run a policy on given episodes of a batched simulator and collect their metrics.

Episodes are pure functions of their id, so which env runs which episode, and in what
order, does not change any result: an env that finishes takes the next id from the queue.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from sda.sim.metrics import METRIC_NAMES
from sda.sim.simulator import IDLE_EPISODE, SocialNavSim

Policy = Callable[[SocialNavSim, dict], np.ndarray]


def run_episodes(sim: SocialNavSim, policy: Policy, episode_ids, progress=None) -> list[dict]:
    """Metrics of every episode in ``episode_ids`` (unique ids), in that order."""
    queue = [int(i) for i in episode_ids]
    if len(set(queue)) != len(queue):
        raise ValueError("episode_ids must be unique")
    if not queue:
        return []
    results: dict[int, dict] = {}
    first = queue[: sim.num_envs]
    queue = queue[sim.num_envs:]
    active = np.zeros(sim.num_envs, dtype=bool)
    active[: len(first)] = True
    obs = sim.reset(episode_ids=first + [IDLE_EPISODE] * (sim.num_envs - len(first)))
    while active.any():
        actions = np.where(active[:, None], policy(sim, obs), 0.0)
        obs, _, terminated, truncated = sim.step(actions)
        finished = np.nonzero(terminated | truncated)[0]
        for e in finished:
            if active[e]:
                results[int(sim.episode_id[e])] = sim.episode_metrics[e]
                if progress is not None:
                    progress(sim.episode_metrics[e])
        if len(finished):
            refill = [queue.pop(0) if queue else IDLE_EPISODE for _ in finished]
            active[finished[[r == IDLE_EPISODE for r in refill]]] = False
            obs = sim.reset(np.isin(np.arange(sim.num_envs), finished), episode_ids=refill)
    return [results[i] for i in episode_ids]


def summarize(rows: list[dict]) -> dict:
    """Mean of each metric over episodes (NaN-aware: FD only counts found episodes)."""
    out = {}
    for k in METRIC_NAMES:
        values = np.array([r[k] for r in rows], dtype=np.float64)
        out[k] = float(values[~np.isnan(values)].mean()) if (~np.isnan(values)).any() else float("nan")
    return out
