"""Run logging through TorchRL's loggers: CSV always, wandb (offline by default) too.

Scalars are keyed by collected frames. ``truncate`` drops CSV rows logged after the
checkpoint a resumed run restarts from, so its curve has no duplicated stretch.
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path

import torch
from torchrl.record.loggers import CSVLogger


class RunLogger:
    def __init__(self, out_dir: Path, exp_name: str, backends, project: str = "sda", wandb_mode: str = "offline",
                 progress: bool = True, config: dict | None = None):
        self.out_dir = Path(out_dir)
        self.progress = progress
        self.csv = CSVLogger(exp_name="csv", log_dir=str(self.out_dir))
        self.loggers = [self.csv]
        if "wandb" in backends:
            os.environ.setdefault("WANDB_MODE", wandb_mode)
            os.environ.setdefault("WANDB_SILENT", "true")
            from torchrl.record.loggers.wandb import WandbLogger
            wandb = WandbLogger(exp_name=exp_name, save_dir=str(self.out_dir), project=project,
                                offline=wandb_mode == "offline", config=config)
            self.loggers.append(wandb)

    @property
    def scalars_dir(self) -> Path:
        return Path(self.csv.experiment.log_dir) / "scalars"

    def log(self, scalars: dict, step: int):
        for logger in self.loggers:
            for name, value in scalars.items():
                logger.log_scalar(name, float(value), step=step)

    def truncate(self, max_step: int):
        for path in self.scalars_dir.rglob("*.csv") if self.scalars_dir.is_dir() else []:
            rows = [r for r in path.read_text().splitlines() if r and int(float(r.split(",")[0])) <= max_step]
            path.write_text("".join(r + "\n" for r in rows))

    def close(self):
        for logger in self.loggers[1:]:
            logger.experiment.finish()


def machine_description(device: str = "cpu") -> str:
    """CPU model and cores (and the GPU, when training on one): what a reported number ran on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    text = f"{cpu}, {os.cpu_count()} cores"
    if str(device).startswith("cuda") and torch.cuda.is_available():
        text += f", {torch.cuda.get_device_name(0)}"
    return text


def write_run_info(out_dir: Path, device: str, threads: int):
    """``run_info.json``: the machine, threads and library versions of a training run."""
    info = {"machine": machine_description(device), "threads": threads, "device": str(device),
            "torch": torch.__version__, "python": platform.python_version()}
    (Path(out_dir) / "run_info.json").write_text(json.dumps(info, indent=2))
