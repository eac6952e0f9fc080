"""Stop signals: a run writes a checkpoint at the next batch boundary and stops; resumed,
it continues mid-segment exactly as if it had never stopped (sync collector), stage 2
with its replay buffer."""

import os
import signal
from pathlib import Path

import pytest
import torch

from sda.checkpoint import load_checkpoint
from sda.models.config import ModelConfig
from sda.sim.config import make_config
from sda.train.interruption import TrainingInterrupted
from sda.train.logs import RunLogger
from sda.train.stage1 import Stage1Trainer
from tests.stage_runs import config, stage2
from tests.test_train import SMALL_MODEL


def read_rows(run, name):
    return (run / "csv" / "scalars" / f"{name}.csv").read_text().splitlines()


def signal_after(trainer, batches: int, signum=signal.SIGTERM):
    """Make the trainer's process receive ``signum`` while it trains its ``batches``-th batch."""
    train_batch, count = trainer.train_batch, [0]

    def wrapped(*args):
        train_batch(*args)
        count[0] += 1
        if count[0] == batches:
            os.kill(os.getpid(), signum)
    trainer.train_batch = wrapped
    return trainer


def stage1(run, frames=256):
    cfg = config(total_frames=frames, checkpoint_every=128, env=make_config(max_steps=20),
                 model=ModelConfig(**SMALL_MODEL))  # 2 batches of 64 frames per segment
    return Stage1Trainer(cfg, run, RunLogger(run, "t", ["csv"], progress=False))


def test_a_stop_signal_mid_segment_checkpoints_and_the_resumed_run_matches_an_uninterrupted_one(tmp_path):
    whole = stage1(tmp_path / "whole")
    whole.train()
    cut = signal_after(stage1(tmp_path / "cut"), 3)  # batch 1 of segment 2
    handler = signal.getsignal(signal.SIGTERM)
    with pytest.raises(TrainingInterrupted, match="SIGTERM"):
        cut.train()
    state = load_checkpoint(cut.checkpoints.latest())
    assert state["frames"] == 192 and state["batch_in_segment"] == 1 and ".run" in state["sidecars"]
    assert signal.getsignal(signal.SIGTERM) is handler  # the run's handler is gone again
    resumed = stage1(tmp_path / "cut")
    resumed.resume()
    assert resumed.batch_in_segment == 1
    resumed.train()
    for name in ("train/loss_objective", "episode/return", "train/explained_variance"):
        assert read_rows(tmp_path / "cut", name) == read_rows(tmp_path / "whole", name), name
    for a, b in zip(whole.agent.modules.state_dict().values(), resumed.agent.modules.state_dict().values()):
        assert torch.equal(a, b)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGUSR1])
def test_each_stop_signal_asks_once_and_a_second_one_stops_at_once(signum):
    from sda.train.interruption import StopSignals
    before = signal.getsignal(signum)
    with StopSignals() as stop:
        os.kill(os.getpid(), signum)
        assert stop.requested == signal.Signals(signum).name
        with pytest.raises(KeyboardInterrupt, match="again: stopping at once"):
            os.kill(os.getpid(), signum)
    assert signal.getsignal(signum) is before


def test_a_stop_signal_at_a_segment_end_stops_after_that_checkpoint(tmp_path):
    cut = signal_after(stage1(tmp_path), 2)  # the last batch of segment 1
    with pytest.raises(TrainingInterrupted):
        cut.train()
    state = load_checkpoint(cut.checkpoints.latest())
    assert state["frames"] == 128 and state.get("batch_in_segment", 0) == 0 and not state["sidecars"]


def test_an_altered_run_state_is_refused(tmp_path):
    cut = signal_after(stage1(tmp_path), 1)
    with pytest.raises(TrainingInterrupted):
        cut.train()
    sidecar = cut.checkpoints.latest().with_suffix(".run")
    sidecar.write_bytes(sidecar.read_bytes() + b"x")
    with pytest.raises(ValueError, match="does not match the digest"):
        stage1(tmp_path).resume()


class MarkerPayload:
    """A pickle that, unpickled as an object, creates a file: what a crafted sidecar of a
    shared run directory would do with code of its own."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (Path(self.marker).touch, ())


def test_a_crafted_run_state_sidecar_cannot_run_code_on_resume(tmp_path):
    """The exact attack: a pickled object saved as the ``.run`` sidecar, and the
    (rewritable) checkpoint edited to carry that file's digest and a mid-segment batch.
    Resuming refuses the file, naming it, and the payload never runs."""
    from sda.checkpoint import tree_digest
    run, marker = tmp_path / "run", tmp_path / "payload_ran"
    stage1(run).train()  # a finished segment checkpoint to edit
    ckpt = stage1(run).checkpoints.latest()
    sidecar = ckpt.with_suffix(".run")
    torch.save(MarkerPayload(marker), sidecar)
    state = torch.load(ckpt, weights_only=True)
    state.update(sidecars={".run": tree_digest(sidecar)}, batch_in_segment=1, finalized=False)
    torch.save(state, ckpt)
    resumed = stage1(run)
    with pytest.raises(ValueError, match=r"ckpt_000000000256\.run is not an SDA run-state file"):
        resumed.resume()
    assert not marker.exists()


@pytest.mark.slow
def test_stage2_resumed_mid_run_gives_the_adapter_of_an_uninterrupted_run(tmp_path, stage1_run):
    whole = stage2(tmp_path / "whole", stage1_run, frames=1024)  # 16 batches of 64, a checkpoint every 8
    whole.train()
    cut = signal_after(stage2(tmp_path / "cut", stage1_run, frames=1024), 11)
    with pytest.raises(TrainingInterrupted):
        cut.train()
    latest = cut.checkpoints.latest()
    assert {".run", ".replay"} <= set(load_checkpoint(latest)["sidecars"])
    assert latest.with_suffix(".replay").is_dir()
    resumed = stage2(tmp_path / "cut", stage1_run, frames=1024)
    resumed.resume()
    assert len(resumed.buffer) == 11 * 64
    resumed.train()
    for a, b in zip(whole.adapter.state_dict().values(), resumed.adapter.state_dict().values()):
        assert torch.equal(a, b)
    assert read_rows(tmp_path / "cut" / "stage2", "train/mse") == read_rows(tmp_path / "whole" / "stage2", "train/mse")
    kept = sorted((tmp_path / "cut" / "stage2" / "checkpoints").glob("ckpt_*"))
    assert [p.name for p in kept if p.suffix == ".pt"] == ["ckpt_000000000704.pt", "ckpt_000000001024.pt"]
    assert all(p.with_suffix(".pt") in kept for p in kept)  # sidecars are rotated with their checkpoints
