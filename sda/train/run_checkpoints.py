"""A training run's checkpoints: what each segment end and each stop writes into the run
directory, and what a resumed run reads back, checked against the run resuming it (the
same stage, the structural settings of ``sda.checkpoint.STRUCTURAL``) before anything is
loaded. Weights-only snapshots, every ``snapshot_every`` frames, are kept for good beside
the rotating checkpoints (``checkpoints/snapshots/``)."""

from __future__ import annotations

import logging
from pathlib import Path

from sda.checkpoint import Checkpoints, check_compatible
from sda.config import TrainConfig

log = logging.getLogger(__name__)


class RunCheckpoints:
    def __init__(self, out_dir: Path, cfg: TrainConfig, structural: dict, newest_only: tuple[str, ...] = ()):
        self.out_dir, self.cfg, self.structural = Path(out_dir), cfg, structural
        self.checkpoints = Checkpoints(self.out_dir / "checkpoints", newest_only=newest_only)
        self.snapshots = Checkpoints(self.out_dir / "checkpoints" / "snapshots", keep=10**9)  # never rotated
        self.checkpoints.sweep_partial()

    def newest(self) -> tuple[Path, dict]:
        """The newest checkpoint and its state, refused when it is another stage's or was
        trained with another structure."""
        found = self.checkpoints.load_latest()
        if found is None:
            raise FileNotFoundError(f"resume=true but there is no checkpoint under {self.checkpoints.folder}; "
                                    "start without resume=true, or point hydra.run.dir at the run to resume")
        path, state = found
        saved_stage = state["config"].get("stage", 1) if isinstance(state["config"], dict) else None
        if saved_stage != self.cfg.stage:
            raise ValueError(f"resume=true with stage={self.cfg.stage}, but {self.out_dir} holds a stage-{saved_stage} "
                             f"run ({path}): resume it with stage={saved_stage}, or train stage {self.cfg.stage} in a "
                             "fresh directory (hydra.run.dir=...)")
        check_compatible(state["config"], self.cfg.to_dict(), path, self.structural)
        return path, state

    def check_finalized_end(self, path: Path, frames: int, total_frames: int) -> None:
        """A finalized checkpoint (weights only) ends its run: fine when the run asks for no
        more frames, otherwise an error that says how to train on from it."""
        if frames < total_frames:
            raise ValueError(f"{path} is the finalized end of a run at {frames} frames (no optimiser state), and "
                             f"total_frames asks for {total_frames}: train on from it in a fresh directory with "
                             f"init_from={self.out_dir}")
        log.info("%s is the finalized end of this run (%d frames): nothing left to train", path, frames)

    def save(self, state: dict, frames: int, sidecars: dict, segment_end: bool = True) -> Path:
        """Write a checkpoint (atomically, with its sidecars); at a segment end that lands on
        a multiple of ``snapshot_every``, also its weights-only snapshot."""
        path = self.checkpoints.save(state, frames, sidecars)
        if not segment_end:
            return path
        log.info("checkpoint %s", path)
        if self.cfg.snapshot_every and frames % self.cfg.snapshot_every == 0:
            weights = {k: v for k, v in state.items() if k != "optimizer"}
            log.info("snapshot %s", self.snapshots.save(weights, frames))
        return path
