"""What both training stages share: the segmented loop, checkpoints and exact resume.

Training is cut into segments of ``checkpoint_every`` frames. One collector (and its
worker processes) lives for the whole run; each segment reseeds it and every RNG the
run draws from (envs, noise, torch) from (seed, segment) and resets all sub-envs, then
ends with an atomic checkpoint. So a killed run resumed with ``resume=true`` replays
exactly the curve of an uninterrupted one (the price: episodes are truncated at segment
ends, which GAE treats as truncation, not termination); the ``overlapped`` and
``distributed`` collectors cannot be reseeded mid-run and give that exactness up.

SIGTERM, SIGINT and SIGUSR1 (what SLURM sends before it ends or requeues a job) stop a
run at the next batch boundary: it writes a checkpoint there and exits with
``EXIT_INTERRUPTED`` (75). With the sync collector in one process that checkpoint also
keeps the env's state and the collector's carried tensordict (a ``.run`` sidecar), so a
resumed run goes on mid-segment exactly as if it had never stopped; otherwise the rest of
that segment is collected from a fresh seed. A second signal stops at once.

A stage fills in ``make_env_factory``, ``policy``, ``train_batch`` and the trainable state.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import signal
import socket
import time
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiAsyncCollector, MultiSyncCollector
from torchrl.collectors.distributed import DistributedCollector
from torchrl.weight_update import SharedMemWeightSyncScheme
from tqdm import tqdm

from sda.checkpoint import STRUCTURAL, Checkpoints, check_compatible, read_sidecar
from sda.config import COLLECTOR_NAMES, PPOConfig, TrainConfig
from sda.envs.evaluation import evaluate_policy
from sda.envs.recording import paint_frames, record_policy_episode
from sda.train.distributed import Ranks, any_rank, check_in_sync
from sda.train.logs import RunLogger
from sda.train.timing import PhaseClock

log = logging.getLogger(__name__)

EXIT_INTERRUPTED = 75  # sysexits' EX_TEMPFAIL: "try again"; a requeued job resumes
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)
RUN_STATE = ".run"  # the sidecar of an interrupted run's env state


def load_run_state(path: Path) -> dict:
    """An interrupted run's ``.run`` sidecar: tensors and plain data, read with
    ``weights_only=True`` (a file holding anything else, such as a pickled object whose
    unpickling would run code, is refused, naming the file)."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - anything but tensors and plain data
        raise ValueError(f"{path} is not an SDA run-state file (torch.load with weights_only=True failed: "
                         f"{type(err).__name__}): it is not read. Resume from an earlier checkpoint of the run "
                         "(move this checkpoint and its sidecars away)") from None
    if not isinstance(state, dict) or not {"env", "carrier", "carrier_shape", "torch_rng"} <= set(state):
        raise ValueError(f"{path} is not an SDA run-state file (it lacks the env, carrier and rng state): it is "
                         "not read. Resume from an earlier checkpoint of the run (move this checkpoint and its "
                         "sidecars away)")
    return state


class TrainingInterrupted(Exception):
    """A stop signal ended the run after it wrote a checkpoint; resume continues it."""

    def __init__(self, signal_name: str, checkpoint: Path | None):
        super().__init__(f"{signal_name}: stopped at a batch boundary after writing {checkpoint}; "
                         "continue with resume=true (or resume=auto)")
        self.checkpoint = checkpoint


class StopSignals:
    """Catch the stop signals while a run trains: the first one asks the loop to stop at
    the next batch boundary (``requested`` names it), a second one stops at once."""

    def __init__(self):
        self.requested: str | None = None
        self._previous: dict = {}

    def _handle(self, signum, frame):
        name = signal.Signals(signum).name
        if self.requested is not None:
            raise KeyboardInterrupt(f"{name} again: stopping at once, without a checkpoint")
        self.requested = name
        log.warning("%s: writing a checkpoint at the next batch boundary, then stopping (send it again to stop "
                    "at once)", name)

    def __enter__(self):
        try:
            self._previous = {sig: signal.signal(sig, self._handle) for sig in STOP_SIGNALS}
        except ValueError:  # not the main thread (a launcher's worker thread): the default handlers stay
            log.warning("stop signals cannot be caught outside the main thread; a signal stops this run at once")
        return self

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)

EPISODE_METRICS = ("S", "SPS", "F", "CR", "ES", "first_encounter_step", "FD")
HELDOUT_METRICS = ("S", "SPS", "F", "CR", "ES", "first_encounter_step")  # logged as heldout/NAME


def sync_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    return Collector(make_env(seed=seeds[0]), policy, frames_per_batch=frames_per_batch, total_frames=-1,
                     device=device)


def multi_sync_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    # atomic: workers act with the weights of the last update_policy_weights_(), never a mix.
    # Threads: TorchRL would leave the learner max(1, threads - workers), 1 on 2 cores, but
    # workers and learner take turns (sync), so each side gets the cores while it works.
    threads = torch.get_num_threads()
    return MultiSyncCollector([functools.partial(make_env, seed=s) for s in seeds], policy,
                              frames_per_batch=frames_per_batch, total_frames=-1, device=device, cat_results=0,
                              weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
                              num_threads=threads, num_sub_threads=max(threads // len(seeds), 1))


class OverlappedCollector(MultiAsyncCollector):
    """TorchRL's ``MultiAsyncCollector``: the workers collect the next batch while the
    learner trains on this one, so on 2 cores collection and training overlap instead of
    taking turns. Each batch joins one yield per worker, [workers x envs, steps] like
    the other collectors, so PPO's batches are the same size.

    The price, as in APPO or Sample Factory: a batch is collected with the weights of
    one or two updates before (the worker takes new weights between two policy steps,
    wherever it is in its rollout), so PPO's ratio corrects for a slightly older
    behaviour policy, and when the weights land depends on timing. The workers' episodes
    also run on across segments (reseeding would discard the batch in flight), so resume
    is not bit-exact, and two runs of the same seed differ."""

    def iterator(self):
        pending = []
        for data in super().iterator():
            pending.append(data)
            if len(pending) == self.num_workers:
                yield torch.cat(pending, 0)
                pending = []

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        return seed if self.running else super().set_seed(seed, static_seed)

    def reset(self, reset_idx=None):
        if not self.running:  # only before the first batch: then no batch is in flight
            super().reset(reset_idx)


def overlapped_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device,
                         collection: PPOConfig):
    """Worker processes of one thread each; the learner keeps the rest of the cores
    (measured on 2 cores: a learner of 2 threads beside the worker trains 1.5x slower,
    its threads spinning against the worker's)."""
    threads = max(torch.get_num_threads() - len(seeds), 1)
    return OverlappedCollector([functools.partial(make_env, seed=s) for s in seeds], policy,
                               frames_per_batch=frames_per_batch // len(seeds), total_frames=-1, device=device,
                               weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
                               num_threads=threads, num_sub_threads=1)


def threaded_env(make_env, threads: int, seed: int):
    """Build an env in a collector worker, first giving the worker its share of the cores:
    torch's default (every core) in each of the workers and the learner thrashes the
    machine (measured: 2 workers on 2 cores ran 4x slower)."""
    torch.set_num_threads(threads)
    return make_env(seed=seed)


class FlatDistributedCollector(DistributedCollector):
    """TorchRL's ``DistributedCollector`` in sync mode, its batches reshaped from
    [workers, envs, steps] to [workers x envs, steps], the layout of the other collectors.

    TorchRL 0.15's worker cannot be reseeded (its "seeding" instruction fails to parse
    the seed) or reset remotely, so each worker keeps the env seed it was built with and
    its episodes run on across segments: resume is not bit-exact with this collector."""

    def iterator(self):
        for data in super().iterator():
            yield data.flatten(0, 1)

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        return seed

    def reset(self, reset_idx=None):
        pass


def distributed_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    """Workers started by ``collection.launcher``: "mp" on this machine (they share its
    cores with the learner), "submitit" as SLURM jobs with ``collection.slurm``."""
    local = collection.launcher == "mp"
    threads = max(torch.get_num_threads() // len(seeds), 1) if local else torch.get_num_threads()
    return FlatDistributedCollector(
        [functools.partial(threaded_env, make_env, threads, s) for s in seeds], policy,
        frames_per_batch=frames_per_batch, total_frames=frames_per_batch * 10**12,  # endless: -1 never iterates
        device=device, sync=True, launcher=collection.launcher, slurm_kwargs=dict(collection.slurm) or None,
        tcp_port=free_port(), collector_class=Collector, backend="gloo")


def free_port() -> int:
    """A TCP port free on this machine now, for the learner's rendezvous with its workers."""
    with socket.socket() as sock:
        sock.bind(("", 0))
        return sock.getsockname()[1]


# algo.collector -> how to build it from an env factory, one env seed per worker.
COLLECTORS = {"sync": sync_collector, "multi_sync": multi_sync_collector, "overlapped": overlapped_collector,
              "distributed": distributed_collector}
assert set(COLLECTORS) == set(COLLECTOR_NAMES)


def segment_seed(seed: int, segment: int) -> int:
    return seed * 100_003 + segment * 101


class SegmentedTrainer:
    newest_only_sidecars: tuple[str, ...] = ()  # sidecars too large to keep beside every checkpoint

    def __init__(self, cfg: TrainConfig, out_dir: Path, logger: RunLogger, collection: PPOConfig = PPOConfig(),
                 ranks: Ranks = Ranks()):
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
        self.checkpoints = Checkpoints(self.out_dir / "checkpoints", newest_only=self.newest_only_sidecars)
        self.snapshots = Checkpoints(self.out_dir / "checkpoints" / "snapshots", keep=10**9)  # never rotated
        self.checkpoints.sweep_partial()
        self.frames = 0
        self.segment = 0
        self.batch_in_segment = 0  # > 0 only while resuming a run interrupted mid-segment
        self.run_state: dict | None = None  # that run's env and collector state, when it kept them
        self.last_return = math.nan  # the progress bar's last episode return (none until an episode ends)
        self.phases: PhaseClock | None = None  # the batch phase times, while the loop runs
        total, per_segment = cfg.batches
        self.total_batches = max(total // ranks.world, 1)  # batches per rank
        self.segment_batches = max(per_segment // ranks.world, 1)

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

    # ----------------------------------------------------------------- state
    def state_dict(self) -> dict:
        return {**self.trainable_state(), "frames": self.frames, "segment": self.segment,
                "config": self.cfg.to_dict()}

    def resume(self):
        """Continue from the newest checkpoint of this run directory."""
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
        if state.get("finalized"):  # weights only: the run is over
            self.resume_finalized(path, int(state["frames"]))
            return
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

    def resume_finalized(self, path: Path, frames: int):
        total_frames = self.total_batches * self.frames_per_batch * self.ranks.world
        if frames < total_frames:
            raise ValueError(f"{path} is the finalized end of a run at {frames} frames (no optimiser state), and "
                             f"total_frames asks for {total_frames}: train on from it in a fresh directory with "
                             f"init_from={self.out_dir}")
        self.frames = frames
        log.info("%s is the finalized end of this run (%d frames): nothing left to train", path, frames)

    # ----------------------------------------------------------------- loop
    def make_collector(self):
        """The run's collector: built once, reseeded at every segment (``start_segment``)."""
        make = self.make_env_factory()
        seeds = [self.rank_seed() + w for w in range(self.collection.workers)]
        return COLLECTORS[self.collection.collector](make, seeds, self.policy, self.frames_per_batch, self.device,
                                                     self.collection)

    def rank_seed(self) -> int:
        """The seed of this segment on this rank: ranks collect different episodes."""
        return segment_seed(self.cfg.seed, self.segment) + 1_000_003 * self.ranks.rank

    def start_segment(self, collector):
        """Reseed envs, noise and torch from (seed, segment) and restart every sub-env, so
        a segment plays the same whether the run was resumed before it or not. Resuming
        mid-segment, the interrupted run's env state continues it instead; without one
        (other collectors, several ranks) the rest of the segment gets a seed of its own."""
        if self.batch_in_segment and self.run_state is not None:
            collector.env.load_run_state(self.run_state["env"])
            collector._carrier = TensorDict(self.run_state["carrier"], batch_size=self.run_state["carrier_shape"])
            torch.set_rng_state(self.run_state["torch_rng"])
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
            run_state = {"env": collector.env.run_state(), "carrier": collector._carrier.to_dict(),
                         "carrier_shape": list(collector._carrier.batch_size), "torch_rng": torch.get_rng_state()}
            sidecars[RUN_STATE] = functools.partial(torch.save, run_state)
        return self.checkpoints.save(state, self.frames, sidecars)

    def train(self):
        total_frames = self.total_batches * self.frames_per_batch * self.ranks.world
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
            batches = iter(collector)
            while self.frames < total_frames:
                segment_start = self.frames - self.batch_in_segment * self.frames_per_batch * self.ranks.world
                self.start_segment(collector)
                done = self.frames // (self.frames_per_batch * self.ranks.world)
                todo = min(self.segment_batches - self.batch_in_segment, self.total_batches - done)
                for i in range(todo):
                    self.phases.start()
                    started = time.perf_counter()
                    data = next(batches)
                    self.train_batch(data.to(self.device), bar, time.perf_counter() - started)
                    collector.update_policy_weights_()
                    self.batch_in_segment += 1
                    if i < todo - 1 and any_rank(stop.requested is not None, self.ranks):  # mid-segment
                        self.stop_here(self.save_interrupted(collector, stop.requested) if self.ranks.main else None,
                                       stop.requested)
                self.batch_in_segment = 0
                self.segment += 1
                self.on_segment_end()
                if self.evaluation_due(segment_start):
                    self.log_heldout_evaluation()
                check_in_sync(self.synced_module(), self.ranks)
                path = self.save_segment_end() if self.ranks.main else None
                if any_rank(stop.requested is not None, self.ranks) and self.frames < total_frames:
                    self.stop_here(path, stop.requested)

    def evaluation_due(self, segment_start_frames: int) -> bool:
        """Whether this segment crossed a multiple of ``eval_every`` (on rank 0 only)."""
        every = self.cfg.eval_every
        return bool(every) and self.ranks.main and self.frames // every > segment_start_frames // every

    def log_heldout_evaluation(self):
        """The policy, deterministic, on val-split episodes 0..eval_episodes-1 through the
        evaluation's own loop (``evaluate_policy``): the means of S, SPS, F, CR, ES and the
        first-encounter step as ``heldout/*``, and its cost as ``time/eval_s``."""
        started = time.perf_counter()
        episodes = self.cfg.eval_episodes
        env = self.make_env_factory(split="val", num_envs=episodes)(seed=0)
        try:
            rows = evaluate_policy(env, self.eval_policy, range(episodes))
        finally:
            env.close()
        stats = {f"heldout/{k}": float(np.nanmean([r[k] for r in rows])) for k in HELDOUT_METRICS}
        if self.cfg.eval_video_steps:
            self.log_heldout_video()
        stats["time/eval_s"] = time.perf_counter() - started
        self.logger.log(stats, self.frames)
        log.info("held-out evaluation at %d frames: %s", self.frames,
                 ", ".join(f"{k.split('/')[1]} {v:.3f}" for k, v in stats.items()))

    def log_heldout_video(self):
        """The first ``eval_video_steps`` steps of val episode 0, every 5th step drawn top-down."""
        env = self.make_env_factory(split="val", num_envs=1)(seed=0)
        try:
            scene, frames = record_policy_episode(env, self.eval_policy, 0, every=5,
                                                  max_steps=self.cfg.eval_video_steps)
        finally:
            env.close()
        sim = self.cfg.env
        self.logger.log_video("heldout/episode0", paint_frames(scene, frames, sim.hfov_deg, sim.max_depth),
                              self.frames)

    def save_segment_end(self) -> Path:
        state = self.state_dict()
        path = self.checkpoints.save(state, self.frames, self.checkpoint_sidecars())
        log.info("checkpoint %s", path)
        if self.cfg.snapshot_every and self.frames % self.cfg.snapshot_every == 0:
            state.pop("optimizer", None)
            log.info("snapshot %s", self.snapshots.save(state, self.frames))
        return path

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
