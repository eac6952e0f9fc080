"""Run logging through TorchRL's loggers: CSV always; wandb (offline by default) and
TensorBoard when ``logger.backends`` names them.

Scalars are keyed by collected frames. ``truncate`` drops CSV rows logged after the
checkpoint a resumed run restarts from, so its curve has no duplicated stretch. A wandb
run's id is kept in the run directory (``wandb_run_id.txt``), so a resumed run continues
the same wandb run; its group and tags come from the caller (the experiment's name, the
stage, the seed).
"""

from __future__ import annotations

import json
import logging
import math
import os
import platform
import uuid
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import torch
from tensordict import TensorDict
from torchrl.record.loggers import CSVLogger

from sda.sim.metrics import PAPER_METRICS

log = logging.getLogger(__name__)
WANDB_ID_FILE = "wandb_run_id.txt"
# wandb-core writes its debug logs under $WANDB_CACHE_DIR/wandb/logs (else ~/.cache/wandb/logs,
# where they pile up run after run): unless the user chose a place, a run's go to RUN/wandb/logs.
USER_WANDB_CACHE_DIR = os.environ.get("WANDB_CACHE_DIR")


def tensorboard_gif(writer, name: str, images: list, step: int, fps: int):
    """A video in TensorBoard as its own ``add_video`` writes one (an animated GIF in an
    image summary, shown in the Images tab), encoded here with imageio: torch's writer
    encodes with ``moviepy.editor``, which moviepy 2 no longer has."""
    from tensorboard.compat.proto.summary_pb2 import Summary

    gif = imageio.mimwrite("<bytes>", images, format="GIF", duration=1000 / fps, loop=0)
    height, width, channels = np.asarray(images[0]).shape
    image = Summary.Image(height=height, width=width, colorspace=channels, encoded_image_string=gif)
    writer.file_writer.add_summary(Summary(value=[Summary.Value(tag=name, image=image)]), step)
    writer.flush()


class RunLogger:
    def __init__(self, out_dir: Path, exp_name: str, backends, project: str = "sda", wandb_mode: str = "",
                 progress: bool = True, config: dict | None = None, group: str | None = None, tags=()):
        self.out_dir = Path(out_dir)
        self.progress = progress
        self.csv = CSVLogger(exp_name="csv", log_dir=str(self.out_dir))
        self.loggers = [self.csv]
        if "wandb" in backends:
            self.loggers.append(self._wandb(exp_name, project, wandb_mode, config, group, list(tags)))
        if "tensorboard" in backends:
            from torchrl.record.loggers.tensorboard import TensorboardLogger
            self.loggers.append(TensorboardLogger(exp_name="tensorboard", log_dir=str(self.out_dir)))

    def _wandb(self, exp_name, project, mode, config, group, tags):
        """A wandb run in ``mode`` (the config's; "" falls back on WANDB_MODE, then offline),
        with the id this run directory keeps, so a resumed run continues the same run."""
        from torchrl.record.loggers.wandb import WandbLogger

        mode = mode or os.environ.get("WANDB_MODE") or "offline"
        id_file = self.out_dir / WANDB_ID_FILE
        run_id = id_file.read_text().strip() if id_file.is_file() else uuid.uuid4().hex[:8]
        id_file.write_text(run_id + "\n")
        os.environ.setdefault("WANDB_SILENT", "true")
        if USER_WANDB_CACHE_DIR is None:  # read when wandb's service starts: once per process
            os.environ["WANDB_CACHE_DIR"] = str(self.out_dir)
        return WandbLogger(exp_name=exp_name, save_dir=str(self.out_dir), project=project, id=run_id,
                           offline=False, mode=mode, config=config, group=group or exp_name, tags=tags)

    @property
    def scalars_dir(self) -> Path:
        return Path(self.csv.experiment.log_dir) / "scalars"

    def log(self, scalars: dict, step: int):
        for logger in self.loggers:
            for name, value in scalars.items():
                logger.log_scalar(name, float(value), step=step)

    def log_video(self, name: str, images: list, step: int, fps: int = 10):
        """A short video (RGB uint8 frames): a GIF under ``RUN/videos/`` for the CSV
        backend, the video itself for wandb and TensorBoard."""
        videos = self.out_dir / "videos"
        videos.mkdir(exist_ok=True)
        imageio.mimsave(videos / f"{name.replace('/', '_')}_{step:012d}.gif", images, duration=1000 / fps, loop=0)
        clip = torch.from_numpy(np.stack(images)).permute(0, 3, 1, 2).unsqueeze(0)  # (1, T, C, H, W)
        for logger in self.loggers[1:]:
            if type(logger).__name__ == "TensorboardLogger":
                tensorboard_gif(logger.experiment, name, images, step, fps)
                continue
            try:
                logger.log_video(name, clip, step=step, fps=fps)
            except ImportError as err:
                log.warning("%s cannot log videos here (%s); the GIF is in %s", type(logger).__name__, err, videos)

    def truncate(self, max_step: int):
        """Drop the rows logged after ``max_step`` (the frames of the checkpoint a resume
        starts from), so the curves continue without a repeat. A line that is not
        ``step,value`` (an edit, a torn write) is dropped too, with a warning naming it."""
        for path in self.scalars_dir.rglob("*.csv") if self.scalars_dir.is_dir() else []:
            kept = []
            for number, row in enumerate(path.read_text().splitlines(), 1):
                step = _step_of(row)
                if step is None:
                    if row.strip():
                        log.warning("%s line %d is not 'step,value' (%r): dropped on resume", path, number, row[:80])
                elif step <= max_step:
                    kept.append(row)
            path.write_text("".join(r + "\n" for r in kept))

    def close(self):
        for logger in self.loggers[1:]:
            experiment = logger.experiment
            (experiment.finish if hasattr(experiment, "finish") else experiment.close)()


def _step_of(row: str) -> int | None:
    """The step of a ``step,value`` CSV line; None for any other line."""
    try:
        step = float(row.split(",", 1)[0])
    except ValueError:
        return None
    return int(step) if row.count(",") == 1 and math.isfinite(step) else None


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


EPISODE_METRICS = (*PAPER_METRICS, "first_encounter_step", "FD")  # logged as episode/NAME


def episode_stats(data: TensorDict) -> dict:
    """The mean return, count and metrics of the episodes that ended in a collected batch
    (stochastic actions: the training curve, not the held-out one); {} when none ended."""
    done = data["next", "done"].squeeze(-1)
    if not done.any():
        return {}
    stats = {"episode/return": data["next", "episode_reward"][done].mean().item(), "episode/count": float(done.sum())}
    for key in EPISODE_METRICS:
        values = data["next", "episode_metrics", key][done]
        values = values[~torch.isnan(values)]
        if len(values):
            stats[f"episode/{key}"] = values.mean().item()
    return stats
