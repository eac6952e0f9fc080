"""Stage 2 in process: the adapter learns z while every stage-1 weight stays as it was."""

import pytest
import torch

from sda.models.config import ModelConfig
from sda.sim.config import make_config
from sda.train.checkpoint import load_checkpoint
from sda.train.config import PPOConfig, Stage2Config
from sda.train.logs import RunLogger
from sda.train.stage1 import Stage1Trainer
from sda.train.stage2 import Stage2Trainer
from sda.transforms.stack import TransformsConfig

MODEL = ModelConfig(hidden_size=16, cnn_channels=4, perception_dim=16, traj_hidden=32, latent_dim=8)
SIM = dict(num_scenes=1, max_steps=60)
S2 = Stage2Config(history=5, width=16, num_envs=4, rollout_steps=16, batch_size=64, buffer_size=2000,
                  updates_per_batch=16, heldout_steps=16)


def config(tmp_path, **extra):
    return {"seed": 0, "device": "cpu", "total_frames": 64, "checkpoint_every": 64, "resume": False,
            "model": dict(MODEL.__dict__), "transforms": {"traj_length": 5, "traj_frame": "world"},
            "env": make_config(**SIM).to_dict(), "stage2": dict(S2.__dict__)} | extra


@pytest.fixture
def stage1_run(tmp_path):
    run = tmp_path / "stage1"
    Stage1Trainer(config(tmp_path), make_config(**SIM), TransformsConfig(traj_length=5), MODEL,
                  PPOConfig(num_envs=4, rollout_steps=16), run, RunLogger(run, "s1", ["csv"], progress=False)).train()
    return run


def stage2(tmp_path, stage1_checkpoint, model=MODEL, frames=1024, **extra):
    run = tmp_path / "stage2"
    cfg = config(tmp_path, total_frames=frames, checkpoint_every=512, stage1_checkpoint=str(stage1_checkpoint),
                 model=dict(model.__dict__), **extra)
    return Stage2Trainer(cfg, make_config(**SIM), TransformsConfig(traj_length=5), model, S2, run,
                         RunLogger(run, "s2", ["csv"], progress=False))


def read(run, name):
    return [float(r.split(",")[1]) for r in (run / "csv" / "scalars" / f"{name}.csv").read_text().splitlines()]


def test_adapter_learns_z_and_stage1_weights_stay_bit_identical(tmp_path, stage1_run):
    before = load_checkpoint(next((stage1_run / "checkpoints").glob("*.pt")))["model"]
    trainer = stage2(tmp_path, stage1_run)
    trainer.train()
    after = trainer.stage1.modules.state_dict()
    assert before.keys() == after.keys()
    for key in before:
        assert torch.equal(before[key], after[key]), key
    saved = load_checkpoint(trainer.checkpoints.latest())
    for key in before:
        assert torch.equal(before[key], saved["model"][key]), key
    mse = read(trainer.out_dir, "train/mse")
    assert len(mse) == 16 and sum(mse[-4:]) < 0.5 * sum(mse[:4])
    heldout = read(trainer.out_dir, "heldout/cosine")
    assert len(heldout) == 2 and heldout[-1] > 0.5


def test_stage1_checkpoint_problems_are_named(tmp_path, stage1_run):
    with pytest.raises(ValueError, match="needs stage1_checkpoint"):
        stage2(tmp_path, "")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        stage2(tmp_path, tmp_path / "missing.pt")
    with pytest.raises(FileNotFoundError, match="no checkpoint under"):
        stage2(tmp_path, tmp_path)
    other = ModelConfig(**{**MODEL.__dict__, "latent_dim": 16})
    with pytest.raises(ValueError, match="model.latent_dim: checkpoint 8, config 16"):
        stage2(tmp_path, stage1_run, model=other)


def test_stage2_resume_restores_the_adapter(tmp_path, stage1_run):
    trainer = stage2(tmp_path, stage1_run, frames=512)
    trainer.train()
    again = stage2(tmp_path, stage1_run, frames=512)
    again.resume()
    for a, b in zip(trainer.adapter.state_dict().values(), again.adapter.state_dict().values()):
        assert torch.equal(a, b)
    assert again.frames == 512
