"""Evaluate TorchRL policies on fixed episodes of a batched env.

``evaluate_policy`` is the one evaluation loop: every agent, scripted or trained, is a
TorchRL policy played through it, in ``evaluate.py`` and in the held-out evaluations
that training runs every ``eval_every`` frames (it lives below both, so neither imports
the other). Episodes are pure functions of their id, so which sub-env plays which
episode does not change any result: a sub-env that finishes takes the next id from the
env's queue; once the queue is dry it plays ``IDLE_EPISODE``, whose results are dropped.
"""

from __future__ import annotations

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sda.envs.torchrl_env import RECORD_FIELDS, base_env
from sda.sim.failures import FAILURE_CAUSES
from sda.sim.metrics import METRIC_NAMES
from sda.sim.simulator import IDLE_EPISODE


@torch.no_grad()
def evaluate_policy(env, policy, episode_ids, deterministic: bool = True, progress=None) -> list[dict]:
    """Metrics of every episode in ``episode_ids`` (unique), in that order, each played by
    ``policy`` in whichever sub-env took it from the queue."""
    wanted = [int(i) for i in episode_ids]
    if len(set(wanted)) != len(wanted):
        raise ValueError("episode_ids must be unique")
    base_env(env).queue_episodes(wanted)
    base_env(env).sim.task.end_on_success = False  # episodes play on after success (Habitat's evaluation)
    results: dict[int, dict] = {}
    mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    with set_exploration_type(mode):
        td = env.reset()
        while len(results) < len(wanted):
            step, td = env.step_and_maybe_reset(policy(td))
            done = step["next", "done"].squeeze(-1)
            for e in torch.nonzero(done).flatten().tolist():
                metrics = step["next", "episode_metrics"][e]
                eid = int(metrics["episode_id"])
                if eid != IDLE_EPISODE and eid not in results:
                    results[eid] = ({k: float(metrics[k]) for k in METRIC_NAMES} | {"episode_id": float(eid)}
                                    | {k: float(metrics[k]) for k in RECORD_FIELDS})
                    results[eid]["failure_cause"] = FAILURE_CAUSES[int(results[eid]["failure_cause"])]
                    if progress is not None:
                        progress(results[eid])
    return [results[i] for i in wanted]
