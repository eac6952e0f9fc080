"""What both training stages share: the segmented loop, checkpoints and exact resume.

Training is cut into segments of ``checkpoint_every`` frames. One collector (and its
worker processes) lives for the whole run; each segment reseeds it and every RNG the
run draws from (envs, noise, torch) from (seed, segment) and resets all sub-envs, then
ends with an atomic checkpoint. So a killed run resumed with ``resume=true`` replays
exactly the curve of an uninterrupted one (the price: episodes are truncated at segment
ends, which GAE treats as truncation, not termination); the ``overlapped`` and
``distributed`` collectors cannot be reseeded mid-run and give that exactness up. The
``pipelined`` collector collects ahead only within a segment, so a resumed run starts its
segment as the uninterrupted one did, but its arithmetic is not replayed bit for bit.

A stop signal ends a run at a batch boundary with a checkpoint (``interruption``); with
the sync collector in one process it keeps the env state, so a resumed run goes on
mid-segment exactly, otherwise the rest of that segment is collected from a fresh seed.
The collectors are built in ``collectors``, the checkpoints written and read back by
``run_checkpoints``, the held-out evaluation is a segment-end hook (``heldout``), the batch
phase times come from ``timing``.

A stage fills in ``make_env_factory``, ``policy``, ``train_batch`` and the trainable state.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from tqdm import tqdm

from sda.checkpoint import STRUCTURAL, read_sidecar
from sda.config import TrainConfig
from sda.train.collectors import build_collector, collect_ahead
from sda.train.distributed import Ranks, any_rank, check_in_sync
from sda.train.heldout import HeldoutEvaluation
from sda.train.interruption import (
    RUN_STATE,
    StopSignals,
    TrainingInterrupted,
    capture_run_state,
    load_run_state,
    restore_run_state,
)
from sda.train.logs import RunLogger
from sda.train.run_checkpoints import RunCheckpoints
from sda.train.timing import PhaseClock

log = logging.getLogger(__name__)


def segment_seed(seed: int, segment: int) -> int:
    return seed * 100_003 + segment * 101


class SegmentedTrainer:
    newest_only_sidecars: tuple[str, ...] = ()  # sidecars too large to keep beside every checkpoint

    def __init__(self, cfg: TrainConfig, out_dir: Path, logger: RunLogger, ranks: Ranks = Ranks()):
        collection = cfg.algo  # stage 2 too: its config refuses any collector but sync or pipelined, one worker
        if collection.collector == "distributed" and ranks.world > 1:
            raise ValueError("algo.collector=distributed under torchrun: choose one way to scale, DD-PPO ranks "
                             "(torchrun) or distributed collection workers for one learner, not both")
        self.cfg = cfg
        self.collection = collection  # its collector, workers, launcher and slurm say how to collect
        self.ranks = ranks  # DD-PPO: each rank collects apart; frames count all ranks
        self.out_dir = Path(out_dir)
        self.logger = logger
        self.device = torch.device(cfg.device)
        self.frames_per_batch = cfg.frames_per_batch
        self.run_checkpoints = RunCheckpoints(self.out_dir, cfg, self.structural, self.newest_only_sidecars)
        self.checkpoints = self.run_checkpoints.checkpoints  # the rotating ones (the last good one, in errors)
        self.frames = 0
        self.segment = 0
        self.batch_in_segment = 0  # > 0 only while resuming a run interrupted mid-segment
        self.run_state: dict | None = None  # that run's env and collector state, when it kept them
        self.last_return = math.nan  # the progress bar's last episode return (none until an episode ends)
        self.phases: PhaseClock | None = None  # the batch phase times, while the loop runs
        total, per_segment = cfg.batches
        self.total_batches = max(total // ranks.world, 1)  # batches per rank
        self.segment_batches = max(per_segment // ranks.world, 1)
        self.batch_frames = self.frames_per_batch * ranks.world  # frames one batch adds, all ranks together
        self.total_frames = self.total_batches * self.batch_frames  # total_frames after rounding to whole batches

    # -------------------------------------------------------------- to fill in
    policy = None  # the collector's policy module
    eval_policy = None  # what a held-out evaluation deploys, deterministically
    structural = STRUCTURAL  # config keys a checkpoint must share with the run resuming it

    def make_env_factory(self, split: str | None = None, num_envs: int | None = None):
        """A picklable callable ``f(seed=...) -> env`` for one collector worker; with
        ``split`` and ``num_envs``, for a held-out evaluation on that split."""
        raise NotImplementedError

    def train_batch(self, data: TensorDict, bar, collect_seconds: float):
        raise NotImplementedError

    def trainable_state(self) -> dict:
        raise NotImplementedError

    def load_trainable_state(self, state: dict):
        raise NotImplementedError

    def synced_module(self) -> torch.nn.Module:
        """The trained weights, which must be the same on every rank."""
        raise NotImplementedError

    def on_segment_end(self):
        """Called after each segment, before its checkpoint is written."""

    def checkpoint_sidecars(self) -> dict:
        """Suffix -> writer of the files a checkpoint keeps beside it (see ``Checkpoints.save``)."""
        return {}

    def load_sidecars(self, checkpoint: Path, state: dict):
        """Read what ``checkpoint_sidecars`` wrote beside a checkpoint being resumed."""

    def timed(self, section: str):
        """A ``with`` block timed as one section of this batch's update (``PhaseClock``);
        outside the training loop (no clock), untimed."""
        return self.phases.section(section) if self.phases is not None else contextlib.nullcontext()

    def segment_end_hooks(self) -> list:
        """What runs after each segment, before its checkpoint, as ``hook(segment_start,
        frames)``: the held-out evaluation (and its video) on rank 0."""
        if not (self.cfg.eval_every and self.ranks.main):
            return []
        return [HeldoutEvaluation(self.cfg, self.make_env_factory, self.eval_policy, self.logger)]

    # ----------------------------------------------------------------- state
    def state_dict(self) -> dict:
        return {**self.trainable_state(), "frames": self.frames, "segment": self.segment,
                "config": self.cfg.to_dict()}

    def resume(self):
        """Continue from the newest checkpoint of this run directory."""
        path, state = self.run_checkpoints.newest()
        if state.get("finalized"):  # weights only: the run is over
            self.run_checkpoints.check_finalized_end(path, int(state["frames"]), self.total_frames)
            self.frames = int(state["frames"])
            return
        before = state["config"].get("algo", {}).get("collector", "sync")
        if before != self.collection.collector:  # not structural: the run goes on, collecting the new way
            log.warning("%s was collected with algo.collector=%s; it goes on with %s (give algo.collector=%s "
                        "to keep collecting as it did)", path, before, self.collection.collector, before)
        self.load_trainable_state(state)
        self.load_sidecars(path, state)
        self.frames, self.segment = int(state["frames"]), int(state["segment"])
        self.batch_in_segment = int(state.get("batch_in_segment", 0))
        run_state = read_sidecar(path, state, RUN_STATE)
        if run_state is not None:  # tensors and plain data only: a crafted file cannot run code
            self.run_state = load_run_state(run_state)
        self.logger.truncate(self.frames)
        log.info("resumed from %s at %d frames%s", path, self.frames,
                 f", batch {self.batch_in_segment} of segment {self.segment}" if self.batch_in_segment else "")

    # ----------------------------------------------------------------- loop
    def make_collector(self):
        """The run's collector: built once, reseeded at every segment (``start_segment``)."""
        make = self.make_env_factory()
        seeds = [self.rank_seed() + w for w in range(self.collection.workers)]
        return build_collector(make, seeds, self.policy, self.frames_per_batch, self.device, self.collection)

    def rank_seed(self) -> int:
        """The seed of this segment on this rank: ranks collect different episodes."""
        return segment_seed(self.cfg.seed, self.segment) + 1_000_003 * self.ranks.rank

    def start_segment(self, collector):
        """Reseed envs, noise and torch from (seed, segment) and restart every sub-env, so
        a segment plays the same whether the run was resumed before it or not. Resuming
        mid-segment, the interrupted run's env state continues it instead; without one
        (other collectors, several ranks) the rest of the segment gets a seed of its own."""
        if self.batch_in_segment and self.run_state is not None:
            restore_run_state(collector, self.run_state)
            self.run_state = None
            return
        seed = self.rank_seed() + 7_919 * self.batch_in_segment
        torch.manual_seed(seed)
        collector.set_seed(seed)
        collector.reset()

    def keeps_run_state(self) -> bool:
        """Whether an interrupted checkpoint can hold the env state: one process, sync collector."""
        return self.collection.collector == "sync" and self.ranks.world == 1

    def save_interrupted(self, collector, signal_name: str) -> Path:
        """A checkpoint at this batch boundary, mid-segment, with the env state when it can."""
        state = {**self.state_dict(), "batch_in_segment": self.batch_in_segment, "interrupted": signal_name}
        sidecars = self.checkpoint_sidecars()
        if self.keeps_run_state():
            sidecars[RUN_STATE] = functools.partial(torch.save, capture_run_state(collector))
        return self.run_checkpoints.save(state, self.frames, sidecars, segment_end=False)

    def train(self):
        total_frames = self.total_frames
        if self.frames >= total_frames:
            return
        bar = tqdm(total=total_frames, initial=self.frames, unit="frames", disable=not self.logger.progress,
                   dynamic_ncols=True)
        collector = self.make_collector()
        with StopSignals() as stop, contextlib.ExitStack() as cleanup:
            cleanup.callback(bar.close)
            cleanup.callback(collector.shutdown)
            self.phases = PhaseClock(self.policy, collector)
            cleanup.callback(self.phases.close)
            hooks = self.segment_end_hooks()
            batches = iter(collector)
            while self.frames < total_frames:
                segment_start = self.frames - self.batch_in_segment * self.batch_frames
                self.start_segment(collector)
                done = self.frames // self.batch_frames
                todo = min(self.segment_batches - self.batch_in_segment, self.total_batches - done)
                for i in range(todo):
                    self.phases.start()
                    started = time.perf_counter()
                    data = next(batches)
                    if i < todo - 1:
                        collect_ahead(collector)
                    self.train_batch(data.to(self.device), bar, time.perf_counter() - started)
                    collector.update_policy_weights_()
                    self.batch_in_segment += 1
                    if i < todo - 1 and any_rank(stop.requested is not None, self.ranks):  # mid-segment
                        self.stop_here(self.save_interrupted(collector, stop.requested) if self.ranks.main else None,
                                       stop.requested)
                self.batch_in_segment = 0
                self.segment += 1
                self.on_segment_end()
                for hook in hooks:
                    hook(segment_start, self.frames)
                check_in_sync(self.synced_module(), self.ranks)
                path = self.save_segment_end() if self.ranks.main else None
                if any_rank(stop.requested is not None, self.ranks) and self.frames < total_frames:
                    self.stop_here(path, stop.requested)

    def save_segment_end(self) -> Path:
        return self.run_checkpoints.save(self.state_dict(), self.frames, self.checkpoint_sidecars())

    def stop_here(self, path: Path | None, signal_name: str | None):
        """End the run after the checkpoint ``path`` (None on the ranks that write none)."""
        signal_name = signal_name or "a stop signal on another rank"
        check_in_sync(self.synced_module(), self.ranks)
        log.warning("%s: checkpoint %s written at %d frames; stopping", signal_name, path, self.frames)
        raise TrainingInterrupted(signal_name, path)

    def log_batch(self, stats: dict, frames: int, bar, seconds: float, collect_seconds: float):
        """Count the frames (of all ranks), log the batch's scalars and move the progress bar."""
        frames *= self.ranks.world
        self.frames += frames
        stats["time/frames_per_s"] = frames / seconds
        stats["time/collect_share"] = collect_seconds / seconds
        if self.phases is not None:
            stats.update(self.phases.batch(collect_seconds, seconds - collect_seconds))
        self.logger.log(stats, self.frames)
        bar.update(frames)
        self.last_return = stats.get("episode/return", self.last_return)
        shown = "-" if math.isnan(self.last_return) else f"{self.last_return:.1f}"
        bar.set_postfix(fps=f"{stats['time/frames_per_s']:.0f}", ret=shown)


def run_training(trainer: SegmentedTrainer, resume: bool) -> SegmentedTrainer:
    """Train, continuing from the run directory's newest checkpoint when ``resume``."""
    if resume:
        trainer.resume()
    trainer.train()
    return trainer
