"""What several benchmarks share: the training config they build a trainer from, and a
per-call timer. Imported by the benchmark scripts beside it (``python benchmarks/X.py``
puts this folder on ``sys.path``); not part of the installed package."""

from __future__ import annotations

import time
from pathlib import Path

from hydra import compose, initialize_config_dir

from sda.config import TrainConfig, register_configs, train_config

ROOT = Path(__file__).resolve().parents[1]


def trainer_config(exp: str, stage1: str | None, overrides=()) -> tuple[TrainConfig, list[str]]:
    """``+exp=EXP`` with CSV logs only and no held-out evaluation, as stage 2 on the
    stage-1 run ``stage1`` when given, then ``overrides``; also the stage-2 overrides it
    added (for the benchmark's header)."""
    register_configs()
    stage2 = ["stage=2", f"stage1_checkpoint={stage1}"] if stage1 else []
    with initialize_config_dir(str(ROOT / "conf"), version_base=None):
        node = compose("config", [f"+exp={exp}", "logger=csv", "logger.progress=false", "eval_every=0",
                                  *stage2, *overrides])
    return train_config(node), stage2


def per_call_ms(call, calls: int, warmup: int = 10) -> float:
    """Milliseconds per ``call()``, after ``warmup`` untimed calls (oneDNN primitives,
    the allocator, a compiled module's first call)."""
    for _ in range(warmup):
        call()
    started = time.perf_counter()
    for _ in range(calls):
        call()
    return (time.perf_counter() - started) / calls * 1000
