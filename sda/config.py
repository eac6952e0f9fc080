"""Structured (dataclass) schema of the top-level Hydra config.

Registered in Hydra's ConfigStore so a misspelt key or a wrong type fails at start with
Hydra's own message; ``conf/config.yaml`` fills it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

from sda.sim.config import RewardConfig, SimConfig, make_config

AGENTS = ("heuristic", "random")


@dataclass
class MainConfig:
    env: SimConfig = field(default_factory=lambda: SimConfig(split="test"))
    agent: str = "heuristic"
    episodes: int = 8  # evaluated episodes: ids 0 .. episodes-1 of env.split
    num_envs: int = 4
    seed: int = 0


def register_configs():
    cs = ConfigStore.instance()
    cs.store(name="main_schema", node=MainConfig)


def sim_config(cfg) -> SimConfig:
    """The validated SimConfig inside a Hydra config node."""
    env = OmegaConf.to_container(cfg.env, resolve=True)
    env["reward"] = RewardConfig(**env["reward"])
    return make_config(**env)
