"""One way to evaluate any agent on fixed episodes: ids 0..N-1 of a split.

Trained agents are given one checkpoint per training seed; the heuristic expert and the
random policy run once per seed in ``seeds``. Every run plays the same episodes. Returns
the per-episode rows (with the run they belong to) and a summary: each metric's mean per
run, then the mean and standard deviation of those over runs (training seeds).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from sda.agents.heuristic import HeuristicExpert
from sda.eval.agents import TRAINED_AGENTS, load_trained_agent
from sda.eval.policy_eval import evaluate_policy
from sda.eval.rollout import run_episodes, summarize
from sda.eval.video import record_episode, record_policy_episode, write_video
from sda.sim.config import SimConfig
from sda.sim.metrics import METRIC_NAMES
from sda.sim.simulator import SocialNavSim

SCRIPTED_AGENTS = ("heuristic", "random")
AGENTS = SCRIPTED_AGENTS + TRAINED_AGENTS


def scripted_policy(name: str, sim: SocialNavSim, seed: int):
    if name == "heuristic":
        expert = HeuristicExpert(sim)
        return lambda s, obs: expert.act()
    rng = np.random.default_rng(seed)
    return lambda s, obs: rng.uniform(-1, 1, (s.num_envs, 2))


def evaluate(agent: str, sim: SimConfig, episodes: int, num_envs: int, checkpoints=(), seeds=(0,),
             hold_every: int = 0, progress: bool = True) -> tuple[list[dict], dict]:
    if agent not in AGENTS:
        raise ValueError(f"agent={agent!r} is unknown; expected one of {AGENTS}")
    if episodes < 1:
        raise ValueError(f"episodes={episodes} is invalid: at least 1")
    trained = agent in TRAINED_AGENTS
    if trained and not checkpoints:
        raise ValueError(f"agent={agent} needs checkpoints=[PATH, ...] (one stage run directory or file per seed)")
    runs = list(checkpoints) if trained else list(seeds)
    if len({str(r) for r in runs}) != len(runs):
        raise ValueError(f"each run must be given once, got {runs}")
    ids = list(range(episodes))
    rows: list[dict] = []
    bar = tqdm(total=len(runs) * episodes, unit="episode", disable=not progress)
    for run in runs:
        if trained:
            loaded = load_trained_agent(agent, run, sim, hold_every or None)
            env = loaded.make_env(sim, num_envs)
            try:
                result = evaluate_policy(env, loaded.policy, ids, progress=lambda r: bar.update())
            finally:
                env.close()
        else:
            s = SocialNavSim(sim, num_envs=num_envs, seed=int(run))
            result = run_episodes(s, scripted_policy(agent, s, int(run)), ids, progress=lambda r: bar.update())
        rows += [{"run": str(run)} | r for r in result]
    bar.close()
    per_run = {str(run): summarize([r for r in rows if r["run"] == str(run)]) for run in runs}
    summary = {"agent": agent, "split": sim.split, "episodes": episodes, "per_run": per_run,
               "mean": {k: float(np.mean([p[k] for p in per_run.values()])) for k in METRIC_NAMES},
               "std": {k: float(np.std([p[k] for p in per_run.values()], ddof=1)) if len(runs) > 1 else 0.0
                       for k in METRIC_NAMES}}
    return rows, summary


def record_videos(agent: str, sim: SimConfig, run, episode_ids, out_dir: Path, num_envs: int = 1,
                  hold_every: int = 0) -> list[Path]:
    """Top-down GIFs of the given episodes as played by one run of ``agent``."""
    loaded = load_trained_agent(agent, run, sim, hold_every or None) if agent in TRAINED_AGENTS else None
    paths = []
    for eid in episode_ids:
        if loaded is not None:
            env = loaded.make_env(sim, num_envs)
            scene, frames = record_policy_episode(env, loaded.policy, int(eid))
            env.close()
        else:
            s = SocialNavSim(sim, num_envs=num_envs, seed=int(run))
            scene, frames = record_episode(s, scripted_policy(agent, s, int(run)), int(eid))
        paths.append(write_video(scene, frames, Path(out_dir) / f"{agent}_episode{int(eid)}.gif",
                                 hfov_deg=sim.hfov_deg, max_depth=sim.max_depth))
    return paths
