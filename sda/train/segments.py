"""What both training stages share: the segmented loop, checkpoints and exact resume.

Training is cut into segments of ``checkpoint_every`` frames. Each segment starts its
envs afresh from a seed derived from (seed, segment) and ends with an atomic checkpoint,
so a killed run resumed with ``resume=true`` replays exactly the curve of an
uninterrupted one (the price: episodes are truncated at segment ends, which GAE treats
as truncation, not termination). A stage fills in ``make_env_factory``, ``policy``,
``train_batch`` and the trainable state.
"""

from __future__ import annotations

import functools
import logging
import math
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiSyncCollector
from tqdm import tqdm

from sda.train.checkpoint import STRUCTURAL, Checkpoints, check_compatible, load_checkpoint
from sda.train.logs import RunLogger

log = logging.getLogger(__name__)

EPISODE_METRICS = ("S", "SPS", "F", "CR", "ES", "first_encounter_step", "FD")


class SegmentedTrainer:
    def __init__(self, cfg: dict, out_dir: Path, logger: RunLogger, frames_per_batch: int, workers: int):
        self.cfg = cfg
        self.out_dir = Path(out_dir)
        self.logger = logger
        self.device = torch.device(cfg["device"])
        self.frames_per_batch, self.workers = frames_per_batch, workers
        self.checkpoints = Checkpoints(self.out_dir / "checkpoints")
        self.frames = 0
        self.segment = 0
        self.last_return = math.nan  # shown on the progress bar until an episode ends
        self.segment_batches = max(cfg["checkpoint_every"] // frames_per_batch, 1)
        self.total_batches = max(math.ceil(cfg["total_frames"] / frames_per_batch), 1)

    # -------------------------------------------------------------- to fill in
    policy = None  # the collector's policy module
    structural = STRUCTURAL  # config keys a checkpoint must share with the run resuming it

    def make_env_factory(self):
        """A picklable callable ``f(seed=...) -> env`` for one collector worker."""
        raise NotImplementedError

    def train_batch(self, data: TensorDict, bar, collect_seconds: float):
        raise NotImplementedError

    def trainable_state(self) -> dict:
        raise NotImplementedError

    def load_trainable_state(self, state: dict):
        raise NotImplementedError

    def on_segment_end(self):
        """Called after each segment, before its checkpoint is written."""

    # ----------------------------------------------------------------- state
    def state_dict(self) -> dict:
        return {**self.trainable_state(), "frames": self.frames, "segment": self.segment,
                "torch_rng": torch.get_rng_state(), "config": self.cfg}

    def resume(self):
        """Continue from the newest checkpoint of this run directory."""
        path = self.checkpoints.latest()
        if path is None:
            raise FileNotFoundError(f"resume=true but there is no checkpoint under {self.checkpoints.folder}; "
                                    "start without resume=true, or point hydra.run.dir at the run to resume")
        state = load_checkpoint(path)
        check_compatible(state["config"], self.cfg, path, self.structural)
        self.load_trainable_state(state)
        torch.set_rng_state(state["torch_rng"])
        self.frames, self.segment = int(state["frames"]), int(state["segment"])
        self.logger.truncate(self.frames)
        log.info("resumed from %s at %d frames", path, self.frames)

    # ----------------------------------------------------------------- loop
    def make_collector(self, segment: int):
        seed = self.cfg["seed"] * 100_003 + segment * 101
        make = self.make_env_factory()
        frames = self.segment_batches * self.frames_per_batch
        if self.workers == 1:
            return Collector(make(seed=seed), self.policy, frames_per_batch=self.frames_per_batch,
                             total_frames=frames, device=self.device)
        return MultiSyncCollector([functools.partial(make, seed=seed + w) for w in range(self.workers)],
                                  self.policy, frames_per_batch=self.frames_per_batch, total_frames=frames,
                                  device=self.device, cat_results=0)

    def train(self):
        total_frames = self.total_batches * self.frames_per_batch
        bar = tqdm(total=total_frames, initial=self.frames, unit="frames", disable=not self.logger.progress,
                   dynamic_ncols=True)
        try:
            while self.frames < total_frames:
                batches = min(self.segment_batches, self.total_batches - self.frames // self.frames_per_batch)
                collector = self.make_collector(self.segment)
                try:
                    started = time.perf_counter()
                    for i, data in enumerate(collector):
                        if i >= batches:
                            break
                        collected = time.perf_counter()
                        self.train_batch(data.to(self.device), bar, collected - started)
                        collector.update_policy_weights_()
                        started = time.perf_counter()
                finally:
                    collector.shutdown()
                self.segment += 1
                self.on_segment_end()
                path = self.checkpoints.save(self.state_dict(), self.frames)
                log.info("checkpoint %s", path)
        finally:
            bar.close()

    def log_batch(self, stats: dict, frames: int, bar, seconds: float, collect_seconds: float):
        """Count the frames, log the batch's scalars and move the progress bar."""
        self.frames += frames
        stats["time/frames_per_s"] = frames / seconds
        stats["time/collect_share"] = collect_seconds / seconds
        self.logger.log(stats, self.frames)
        bar.update(frames)
        self.last_return = stats.get("episode/return", self.last_return)
        bar.set_postfix(fps=f"{stats['time/frames_per_s']:.0f}", ret=f"{self.last_return:.1f}")

    @staticmethod
    def episode_stats(data: TensorDict) -> dict:
        done = data["next", "done"].squeeze(-1)
        if not done.any():
            return {}
        stats = {"episode/return": data["next", "episode_reward"][done].mean().item(),
                 "episode/count": float(done.sum())}
        for key in EPISODE_METRICS:
            values = data["next", "episode_metrics", key][done]
            values = values[~torch.isnan(values)]
            if len(values):
                stats[f"episode/{key}"] = values.mean().item()
        return stats


def run_training(trainer: SegmentedTrainer, resume: bool) -> SegmentedTrainer:
    """Train, continuing from the run directory's newest checkpoint when ``resume``."""
    if resume:
        trainer.resume()
    trainer.train()
    return trainer
