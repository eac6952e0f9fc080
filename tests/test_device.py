"""``device=``: the same code on the GPU where there is one; here on the CPU, where only the
CUDA-specific assertions are skipped."""

import pytest
import torch

from sda.config import EvalConfig
from sda.eval.runner import evaluate
from sda.sim.config import make_config
from sda.train.logs import RunLogger
from sda.train.stage1 import Stage1Trainer
from tests.stage_runs import config, stage2

DEVICE = "cuda" if torch.cuda.is_available() else "cpu"
on_cuda = pytest.mark.skipif(DEVICE != "cuda", reason="CUDA-specific: no GPU on this machine")


@pytest.mark.slow
def test_stage1_stage2_and_their_evaluation_run_with_the_networks_on_the_device(tmp_path):
    run = tmp_path / "stage1"
    first = Stage1Trainer(config(device=DEVICE, total_frames=128), run, RunLogger(run, "s1", ["csv"], progress=False))
    first.train()  # collection (primers, env on CPU), GAE, replay buffer and updates
    second = stage2(tmp_path, run, frames=128, device=DEVICE)
    second.train()  # the frozen policy, the adapter, its replay and held-out check
    for module in (first.agent.modules, second.adapter):
        assert {p.device.type for p in module.parameters()} == {torch.device(DEVICE).type}
    cfg = EvalConfig(env=make_config(split="test", num_scenes=1, max_steps=30), agent="stage2",
                     checkpoints=[str(second.out_dir)], episodes=2, num_envs=2, progress=False)
    rows, summary = evaluate(cfg)  # checkpoints load onto the CPU wherever they were trained
    assert len(rows) == 2 and 0.0 <= summary["mean"]["S"] <= 1.0


@on_cuda
def test_the_networks_really_use_the_gpu(tmp_path):
    torch.cuda.reset_peak_memory_stats()
    run = tmp_path / "stage1"
    Stage1Trainer(config(device="cuda"), run, RunLogger(run, "s1", ["csv"], progress=False)).train()
    assert torch.cuda.max_memory_allocated() > 0
