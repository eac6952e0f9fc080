"""Tiny stage-1 and stage-2 runs shared by the stage-2 and evaluation tests."""

import dataclasses

import pytest

from sda.config import PPOConfig, TrainConfig
from sda.models.config import ModelConfig, Stage2Config
from sda.sim.config import make_config
from sda.train.logs import RunLogger
from sda.train.stage1 import Stage1Trainer
from sda.train.stage2 import Stage2Trainer
from sda.transforms.stack import TransformsConfig

MODEL = ModelConfig(hidden_size=16, cnn_channels=4, perception_dim=16, traj_hidden=32, latent_dim=8)
SIM = make_config(num_scenes=1, max_steps=60)
S2 = Stage2Config(history=5, width=16, num_envs=4, rollout_steps=16, batch_size=64, buffer_size=2000,
                  updates_per_batch=16, heldout_steps=16, heldout_envs=4)
CONFIG = TrainConfig(total_frames=64, checkpoint_every=64, env=SIM, transforms=TransformsConfig(traj_length=5),
                     model=MODEL, algo=PPOConfig(num_envs=4, rollout_steps=16), stage2=S2)


def config(**changes) -> TrainConfig:
    return dataclasses.replace(CONFIG, **changes)


@pytest.fixture
def stage1_run(tmp_path):
    run = tmp_path / "stage1"
    Stage1Trainer(config(), run, RunLogger(run, "s1", ["csv"], progress=False)).train()
    return run


def stage2(tmp_path, stage1_checkpoint, model=MODEL, frames=1024, **changes):
    run = tmp_path / "stage2"
    cfg = config(stage=2, total_frames=frames, checkpoint_every=512, stage1_checkpoint=str(stage1_checkpoint),
                 model=model, **changes)
    return Stage2Trainer(cfg, run, RunLogger(run, "s2", ["csv"], progress=False))
