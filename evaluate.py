"""Evaluation entry point: run an agent on fixed episodes and print the paper's metrics.

    python evaluate.py                                  # heuristic expert, 8 test episodes
    python evaluate.py agent=random episodes=100 num_envs=10 env.n_humans=2
"""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from sda.agents.heuristic import HeuristicExpert
from sda.config import AGENTS, register_configs, sim_config
from sda.eval.rollout import run_episodes
from sda.eval.tables import metrics_table
from sda.sim.simulator import SocialNavSim

log = logging.getLogger(__name__)
register_configs()


def make_policy(name: str, sim: SocialNavSim, seed: int):
    if name == "heuristic":
        expert = HeuristicExpert(sim)
        return lambda s, obs: expert.act()
    if name == "random":
        rng = np.random.default_rng(seed)
        return lambda s, obs: rng.uniform(-1, 1, (s.num_envs, 2))
    raise ValueError(f"agent={name!r} is unknown; expected one of {AGENTS}")


@hydra.main(version_base=None, config_path="conf", config_name="evaluate")
def main(cfg: DictConfig) -> None:
    sim = SocialNavSim(sim_config(cfg.env), num_envs=cfg.num_envs, seed=cfg.seed)
    policy = make_policy(cfg.agent, sim, cfg.seed)
    rows = run_episodes(sim, policy, range(cfg.episodes))
    out = Path(HydraConfig.get().runtime.output_dir)
    with open(out / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(metrics_table({f"{cfg.agent} ({cfg.env.split}, {cfg.episodes} episodes)": rows}))
    log.info("per-episode metrics written to %s", out / "episodes.csv")


if __name__ == "__main__":
    main()
