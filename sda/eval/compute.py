"""Compute and latency of evaluated agents (the report's ``--compute`` columns).

* parameters: every weight the deployed policy uses (stage 2: the frozen stage-1 network
  and the adapter);
* latency: one policy call at batch 1 on the CPU, median and p95 over ``steps`` calls on
  a real episode (the env steps between calls are not timed), at the stated threads;
* training compute: frames of the checkpoint, the training time as the sum of its batch
  times from the run's CSV log (``time/frames_per_s``), and the machine recorded in
  ``run_info.json`` by ``train.py`` (older runs: not recorded).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type
from tqdm import tqdm

from sda.checkpoint import resolve_checkpoint
from sda.config import EvalConfig
from sda.eval.agents import AGENTS, TRAINED_AGENTS
from sda.eval.plots import read_curve
from sda.eval.runner import read_summary
from sda.models.loading import load_agent
from sda.sim.config import make_config


def parameter_count(agent: str, run) -> int:
    if agent not in TRAINED_AGENTS:
        return 0
    loaded = load_agent(run, agent)
    modules = [loaded.stage1.modules] + ([loaded.adapter] if loaded.adapter is not None else [])
    return sum(p.numel() for m in modules for p in m.parameters())


@torch.no_grad()
def latency_ms(agent: str, run, steps: int = 2000) -> tuple[float, float]:
    """Median and p95 of one policy call at batch 1, in milliseconds."""
    cfg = EvalConfig(agent=agent, checkpoints=[str(run)] if agent in TRAINED_AGENTS else [],
                     seeds=[0] if agent in TRAINED_AGENTS else [int(run)], progress=False)
    env, policy = AGENTS[agent](run, cfg)(make_config(split="test"), 1)
    times = []
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        for _ in range(steps):
            start = time.perf_counter()
            td = policy(td)
            times.append(time.perf_counter() - start)
            _, td = env.step_and_maybe_reset(td)
    env.close()
    ms = np.array(times[50:]) * 1e3  # the first calls pay for warm-up
    return float(np.median(ms)), float(np.percentile(ms, 95))


def training_seconds(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(frames, training seconds so far) after each logged batch of a run directory: the
    running sum of each batch's frames over its logged ``time/frames_per_s`` (empty when
    the run logged none)."""
    curve = Path(folder) / "csv" / "scalars" / "time" / "frames_per_s.csv"
    if not curve.is_file():
        return np.zeros(0), np.zeros(0)
    rows = np.loadtxt(curve, delimiter=",", ndmin=2)
    steps = np.diff(np.concatenate([[0.0], rows[:, 0]]))
    return rows[:, 0], np.cumsum(steps / rows[:, 1])


def evaluations_in_time(folder: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(training seconds, value) of each logged evaluation of curve ``name`` (``heldout/S``):
    an evaluation made at frame f is timed at the end of the first batch that reached f,
    by :func:`training_seconds` (the evaluations' own time is not counted)."""
    frames, elapsed = training_seconds(folder)
    steps, values = read_curve(folder, name)
    reached = np.searchsorted(frames, steps)  # index of the first batch at or past each evaluation
    seconds = np.where(reached < len(frames), elapsed[np.minimum(reached, len(frames) - 1)], np.inf)
    return seconds, values


def training_compute(run) -> dict:
    """Frames, training time and machine of the run behind a checkpoint (or run dir)."""
    checkpoint = resolve_checkpoint(run, "checkpoints")
    folder = checkpoint.parent.parent
    frames, elapsed = training_seconds(folder)
    frames, seconds = (int(frames[-1]), float(elapsed[-1])) if len(frames) else (0, float("nan"))
    info = folder / "run_info.json"
    machine = json.loads(info.read_text()).get("machine", "?") if info.is_file() else "not recorded"
    return {"frames": frames, "train_hours": seconds / 3600, "machine": machine}


def compute_table(rows: dict[str, Path], fmt: str = "markdown", steps: int = 2000) -> str:
    header = ["method", "parameters", f"latency ms, median / p95 ({torch.get_num_threads()} threads)",
              "training frames", "training time h", "machine"]
    lines = []
    for name, folder in tqdm(rows.items(), desc="compute", unit="row"):
        summary = read_summary(folder)
        agent, run = summary["agent"], next(iter(summary["per_run"]))
        median, p95 = latency_ms(agent, run, steps)
        cells = [name, f"{parameter_count(agent, run):,}", f"{median:.2f} / {p95:.2f}"]
        if agent in TRAINED_AGENTS:
            c = training_compute(run)
            cells += [f"{c['frames']:,}", f"{c['train_hours']:.2f}", c["machine"]]
        else:
            cells += ["-", "-", "-"]
        lines.append(cells)
    if fmt == "latex":
        return "\n".join([r"\begin{tabular}{l" + "c" * (len(header) - 1) + "}", " & ".join(header) + r" \\",
                          *(" & ".join(c) + r" \\" for c in lines), r"\end{tabular}"])
    return "\n".join(["| " + " | ".join(header) + " |", "|---" * len(header) + "|",
                      *("| " + " | ".join(c) + " |" for c in lines)])
