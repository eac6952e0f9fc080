"""Structured (dataclass) schema of the Hydra configs.

Registered in Hydra's ConfigStore so a misspelt key or a wrong type fails at start with
Hydra's own message. ``conf/config.yaml`` (training) and ``conf/evaluate.yaml`` fill them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

from sda.models.config import ModelConfig
from sda.sim.config import RewardConfig, SimConfig, make_config
from sda.train.config import LoggerConfig, PPOConfig, Stage2Config
from sda.transforms.stack import TransformsConfig


@dataclass
class TrainConfig:
    exp_name: str = "default"
    stage: int = 1  # 1: PPO with privileged inputs; 2: the adapter, on a frozen stage-1 policy
    stage1_checkpoint: str = ""  # stage 2: a stage-1 checkpoint file or run directory
    total_frames: int = 20_000
    checkpoint_every: int = 10_000  # frames; rounded down to whole batches
    resume: bool = False
    seed: int = 0
    device: str = "cpu"
    env: SimConfig = field(default_factory=SimConfig)
    transforms: TransformsConfig = field(default_factory=TransformsConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    algo: PPOConfig = field(default_factory=PPOConfig)
    stage2: Stage2Config = field(default_factory=Stage2Config)
    logger: LoggerConfig = field(default_factory=LoggerConfig)


@dataclass
class EvalConfig:
    env: SimConfig = field(default_factory=lambda: SimConfig(split="test"))
    agent: str = "heuristic"  # heuristic | random | stage1 | stage1_zero_z | stage2
    checkpoints: list[str] = field(default_factory=list)  # trained agents: one run dir or file per seed
    seeds: list[int] = field(default_factory=lambda: [0])  # scripted agents: one run per seed
    episodes: int = 8  # evaluated episodes: ids 0 .. episodes-1 of env.split
    num_envs: int = 4
    hold_every: int = 0  # stage2: refresh z_hat every k steps; 0: as trained
    videos: list[int] = field(default_factory=list)  # episode ids to draw as top-down GIFs (first run)
    progress: bool = True


def register_configs():
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainConfig)
    cs.store(name="eval_schema", node=EvalConfig)


def sim_config(node) -> SimConfig:
    """The validated SimConfig of a Hydra ``env`` node."""
    env = OmegaConf.to_container(node, resolve=True)
    env["reward"] = RewardConfig(**env["reward"])
    return make_config(**env)


def to_dataclass(node, cls):
    """A plain dataclass instance from a Hydra node of that schema."""
    return cls(**OmegaConf.to_container(node, resolve=True))
