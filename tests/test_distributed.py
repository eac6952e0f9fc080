"""DD-PPO under torchrun with 2 CPU ranks (gloo): the ranks stay bit-identical (checked at
every checkpoint, or the run stops), only rank 0 writes checkpoints, a resumed 2-rank run
continues the same curve, and bad launches stop with one clear message."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # trains, learns or starts processes: not in the quick loop

ROOT = Path(__file__).resolve().parents[1]
TINY = ["+exp=traj5", "env=easy", "logger=csv", "logger.progress=false", "algo.num_envs=4", "algo.rollout_steps=16",
        "algo.minibatches=2", "model.hidden_size=32", "model.cnn_channels=4", "model.perception_dim=32", "threads=1",
        "checkpoint_every=128"]
TORCHRUN = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2", str(ROOT / "train.py")]


def torchrun(run_dir, *overrides, wait=True):
    cmd = [*TORCHRUN, *TINY, *overrides, f"hydra.run.dir={run_dir}"]
    if not wait:
        return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)


def curve(run_dir, name="train/loss_objective"):
    return (Path(run_dir) / "csv" / "scalars" / f"{name}.csv").read_text().splitlines()


def test_two_ranks_train_in_sync_and_resume_on_the_same_curve(tmp_path):
    whole = torchrun(tmp_path / "whole", "total_frames=512", wait=False)  # beside the cut run: one thread a rank
    cut = torchrun(tmp_path / "cut", "total_frames=256")
    assert cut.returncode == 0, cut.stderr[-3000:]
    resumed = torchrun(tmp_path / "cut", "total_frames=512", "resume=true")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    stderr = whole.communicate(timeout=600)[1]
    assert whole.returncode == 0, stderr[-3000:]
    assert sorted(p.name for p in (tmp_path / "whole" / "checkpoints").iterdir()) == [
        "ckpt_000000000384.pt", "ckpt_000000000512.pt"]  # frames of both ranks; rank 0 alone writes
    assert not (tmp_path / "whole" / "rank1" / "checkpoints").exists()
    assert [r.split(",")[0] for r in curve(tmp_path / "whole")] == ["128", "256", "384", "512"]
    assert curve(tmp_path / "cut") == curve(tmp_path / "whole")


def test_ranks_with_different_configs_and_an_unreachable_rendezvous_are_refused(tmp_path):
    """Both at once: the start-up dominates, and the lone rank waits 3 s for its peer."""
    env = dict(os.environ, WORLD_SIZE="2", RANK="0", LOCAL_RANK="0", MASTER_ADDR="127.0.0.1", MASTER_PORT="29577",
               SDA_RENDEZVOUS_TIMEOUT_S="3")
    procs = {
        "torchrun rank 1 has another config than rank 0": subprocess.Popen(
            [*TORCHRUN, *TINY, "total_frames=256", "seed=${oc.env:LOCAL_RANK}",
             f"hydra.run.dir={tmp_path / 'configs'}"],
            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True),
        "could not join the torchrun process group": subprocess.Popen(
            [sys.executable, str(ROOT / "train.py"), *TINY, f"hydra.run.dir={tmp_path / 'alone'}"],
            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)}
    for message, proc in procs.items():
        stderr = proc.communicate(timeout=300)[1]
        assert proc.returncode != 0 and message in stderr, stderr[-3000:]
