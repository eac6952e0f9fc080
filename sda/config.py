"""The one typed config of a training run (``TrainConfig``) and of an evaluation
(``EvalConfig``), and the Hydra schema they give.

Each section is a dataclass declared beside the code it configures (``SimConfig`` in
``sda.sim``, ``TransformsConfig`` in ``sda.transforms``, ``ModelConfig`` and
``Stage2Config`` in ``sda.models``; PPO and logging here). They are registered in Hydra's
ConfigStore, so a misspelt key fails at start with Hydra's own message, and
``train_config`` / ``eval_config`` turn the composed Hydra node into the dataclass
objects (``OmegaConf.to_object``), which check every type and range on construction
(``sda.config_checks``). Everything downstream reads these objects, never the raw node.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf

from sda.config_checks import CheckedConfig
from sda.models.config import ModelConfig, Stage2Config
from sda.resources import check_memory, config_dirs, env_preset
from sda.sim.config import SimConfig, make_config
from sda.transforms.stack import TransformsConfig

log = logging.getLogger(__name__)

# algo.collector; the classes: sda.train.collectors.COLLECTORS
COLLECTOR_NAMES = ("sync", "pipelined", "multi_sync", "overlapped", "distributed")
STAGE2_COLLECTORS = ("sync", "pipelined")  # the in-process ones: stage 2 has no worker processes
LAUNCHERS = ("mp", "submitit", "submitit_delayed")  # algo.launcher: how collector=distributed starts its workers
LOGGER_BACKENDS = ("csv", "wandb", "tensorboard")
WANDB_MODES = ("offline", "online", "disabled", "")  # "": WANDB_MODE from the environment, else offline


@dataclass
class PPOConfig(CheckedConfig):
    """Recurrent PPO (stage 1), after TorchRL's ``sota-implementations/ppo``."""

    section = "algo"

    # 64 x 32 steps: twice the sub-envs per forward of the 32 x 64 the study trained with, the
    # same 2,048 frames per batch: 1.3x the frames/s on an AVX2 CPU, learning no worse per
    # frame (docs/benchmarks.md)
    num_envs: int = 64  # sub-envs per collector worker, stepped as one batch
    workers: int = 1  # collector processes (collector=multi_sync, overlapped or distributed)
    # how batches are collected (sda.train.collectors): "sync": one TorchRL Collector in this process,
    # taking turns with the learner (runs replay bit for bit, a stop mid-segment resumes exactly);
    # "pipelined": the same collector gathering the next batch in a thread while the learner trains
    # (exactly one update of policy lag; 1.05-1.25x the frames/s on 2 cores, learning per frame not
    # significantly different, but its float results can differ in the last bits from run to run:
    # docs/benchmarks.md); "multi_sync": MultiSyncCollector; "overlapped": MultiAsyncCollector, workers
    # collect while the learner trains (policy lag, inexact resume); "distributed": TorchRL's
    # DistributedCollector, workers joined to this learner by torch.distributed
    collector: str = "sync"
    launcher: str = "mp"  # collector=distributed: "mp" (this machine) or "submitit" (SLURM jobs)
    slurm: dict = field(default_factory=dict)  # collector=distributed, launcher=submitit: submitit's executor settings
    rollout_steps: int = 32  # steps per sub-env per batch: frames_per_batch = envs * workers * steps
    # passes over each batch: 1, Habitat's social-nav ppo_epoch (conf/algo/habitat.yaml); the
    # committed runs trained with 2 (their recipes and preset pin it): 1 trains 1.25x the frames/s,
    # learning per frame not significantly different (docs/benchmarks.md)
    epochs: int = 1
    minibatches: int = 2  # each a set of whole sub-env sequences (the LSTM needs them)
    lr: float = 2.5e-4  # Adam learning rate
    anneal_lr: bool = False  # decay the learning rate linearly to 0 over total_frames
    gamma: float = 0.99  # discount per 0.04 s step
    lmbda: float = 0.95  # GAE lambda
    clip_epsilon: float = 0.2  # PPO ratio clip
    # entropy bonus weight. Habitat's 1e-4: with a TanhNormal the squashed action's entropy is
    # largest at a location of 0, so 0.01 (what the study's runs used; their sweeps pin it) pulls
    # the command towards standing still, and the Baseline's continuation to 10.24M collapsed
    # there (S 0.54 -> 0.09; with 1e-4 0.53: docs/results.md, "Why the Baseline collapses")
    entropy_coef: float = 1e-4
    critic_coef: float = 0.5  # value loss weight
    normalize_advantage: bool = True  # per minibatch (Habitat's PPO does not)
    clip_value: float = 0.0  # > 0: PPO's clipped value loss at this radius (Habitat: 0.2); 0: plain L2
    max_grad_norm: float = 0.5  # gradient clipping (global L2 norm)
    reward_scale: float = 0.1  # rewards seen by PPO (not the logged returns) are multiplied by this

    @property
    def frames_per_batch(self) -> int:
        return self.num_envs * self.workers * self.rollout_steps

    def validate(self):
        for key in ("num_envs", "workers", "rollout_steps", "epochs", "minibatches"):
            self.require(getattr(self, key) >= 1, key, "must be >= 1")
        self.require(self.collector in COLLECTOR_NAMES, "collector", f"one of {COLLECTOR_NAMES}")
        self.require(self.workers == 1 or self.collector != "sync", "workers",
                     "more than one worker needs algo.collector=multi_sync, overlapped or distributed")
        self.require(self.workers == 1 or self.collector != "pipelined", "workers",
                     "algo.collector=pipelined collects in one thread: leave algo.workers at 1")
        self.require(self.launcher in LAUNCHERS, "launcher", f"one of {LAUNCHERS}")
        self.require((self.num_envs * self.workers) % self.minibatches == 0, "minibatches",
                     f"must divide the {self.num_envs * self.workers} sub-env sequences of a batch")
        for key in ("gamma", "lmbda"):
            self.require(0 < getattr(self, key) <= 1, key, "must be in (0, 1]")
        self.require(0 < self.clip_epsilon < 1, "clip_epsilon", "must be in (0, 1)")
        for key in ("lr", "max_grad_norm", "reward_scale"):
            self.require(getattr(self, key) > 0, key, "must be > 0")
        for key in ("entropy_coef", "critic_coef", "clip_value"):
            self.require(getattr(self, key) >= 0, key, "must be >= 0")
        # Upper bounds far above any published setting: past them PPO's loss overflows
        # into NaN a few batches in, which would name no key.
        self.require(self.lr <= 1, "lr", "must be <= 1 (Adam's step size; PPO uses about 1e-4 to 1e-3)")
        for key, most in (("entropy_coef", 1.0), ("critic_coef", 100.0), ("reward_scale", 1e3),
                          ("max_grad_norm", 1e6)):
            self.require(getattr(self, key) <= most, key, f"must be <= {most:g}")


@dataclass
class LoggerConfig(CheckedConfig):
    section = "logger"

    backends: list[str] = field(default_factory=lambda: ["csv", "wandb"])  # CSV always works offline
    project: str = "sda"  # wandb project
    # the config decides: offline (no account or network needed), online or disabled; ""
    # leaves it to the environment's WANDB_MODE, else offline
    wandb_mode: str = "offline"
    progress: bool = True  # a tqdm bar with frames/s and ETA

    def validate(self):
        self.require(set(self.backends) <= set(LOGGER_BACKENDS), "backends", f"entries of {LOGGER_BACKENDS}")
        self.require(self.wandb_mode in WANDB_MODES, "wandb_mode", f"one of {WANDB_MODES}")


DEVICE_KINDS = ("cpu", "cuda")  # what the networks are tested on; the simulation is on the CPU either way


def check_device(device: str) -> None:
    """A clear error, before anything is written, for a device torch does not know, one
    SDA does not support (``mps``, ``xpu``, ...: untested, and some of their kernels
    are missing) or one this machine does not have."""
    import torch

    try:
        kind = torch.device(device).type
    except (RuntimeError, ValueError):
        raise ValueError(f"device={device!r} is invalid: 'cpu', 'cuda' or 'cuda:N'") from None
    if kind not in DEVICE_KINDS:
        raise ValueError(f"device={device!r} is not supported: SDA runs its networks on 'cpu' or 'cuda[:N]'")
    if kind == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device={device!r} but this machine has no CUDA GPU that torch can use "
                         "(torch.cuda.is_available() is False); use device=cpu")
    index = torch.device(device).index
    if kind == "cuda" and index is not None and index >= torch.cuda.device_count():
        raise ValueError(f"device={device!r} but only {torch.cuda.device_count()} CUDA device(s) are visible")


STUDY_TASK = "search"  # the env preset (conf/env/) a training run takes by default: the study's
STAGES = (1, 2)  # 1: PPO with privileged inputs; 2: the adapter, on a frozen stage-1 policy


@dataclass
class TrainConfig(CheckedConfig):
    exp_name: str = "default"  # names the run in the logs
    stage: int = 1  # 1: PPO with privileged inputs; 2: the adapter, on a frozen stage-1 policy
    stage1_checkpoint: str = ""  # stage 2: a stage-1 checkpoint file or run directory
    init_from: str = ""  # start from another run's weights (a checkpoint file or run dir): fine-tuning
    # with a new optimiser and frame count; stage 2 takes the stage-1 policy and the adapter from it
    # env steps to train for, rounded up to whole batches: the study's budget (docs/results.md);
    # +preset=quick trains 20,000 on the small default task
    total_frames: int = 5_120_000
    checkpoint_every: int = 204_800  # env steps between checkpoints (~4 min), rounded down to whole batches
    # env steps between held-out evaluations (deterministic, val-split episodes
    # 0..eval_episodes-1, logged as heldout/S, F, ...), at the first checkpoint at or after
    # each multiple; 0: none. 409,600: about 8 % of the wall time of a default stage-1 run on
    # 2 cores (docs/benchmarks.md)
    eval_every: int = 409_600
    eval_episodes: int = 8
    # with each held-out evaluation, a video of val episode 0's first steps (RUN/videos/,
    # wandb, TensorBoard); 250 steps: 10 s; 0: none
    eval_video_steps: int = 250
    snapshot_every: int = 0  # env steps between weights-only snapshots that are kept for good
    # (checkpoints/snapshots/, to evaluate a run along its budget); 0: none; a multiple of checkpoint_every
    # true: continue from the run directory's newest checkpoint; "auto": continue when the run
    # directory has one and start fresh when it has none, so a stopped sweep can simply be
    # started again (a checkpoint of another network is still refused)
    resume: Any = False
    seed: int = 0  # seeds the model's initialisation, the envs and the policy's sampling
    device: str = "cpu"  # where the networks run ("cuda" on a GPU machine); simulation stays on CPU
    threads: int = 0  # torch/numba threads of this process; 0: the cores divided by the jobs sharing them
    # the study's task (env=search: the calibrated apartments and far starts); env=train is
    # SimConfig's own default, the small task
    env: SimConfig = field(default_factory=lambda: make_config(**env_preset(STUDY_TASK)))
    transforms: TransformsConfig = field(default_factory=TransformsConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    algo: PPOConfig = field(default_factory=PPOConfig)
    stage2: Stage2Config = field(default_factory=Stage2Config)
    logger: LoggerConfig = field(default_factory=LoggerConfig)

    def validate(self):
        self.require(self.stage in STAGES, "stage", f"one of {STAGES} (1: policy, 2: adapter)")
        self.require(self.resume in (True, False, "auto"), "resume", "true, false or auto")
        self.require(self.seed >= 0, "seed", "a non-negative integer")
        self.require(self.threads >= 0, "threads", "0 (automatic) or a number of threads")
        check_device(self.device)
        local_workers = self.algo.workers if self.algo.collector != "distributed" else 1
        check_memory(*(("algo.num_envs", self.algo.num_envs * local_workers) if self.stage == 1
                       else ("stage2.num_envs", self.stage2.num_envs)))
        batch = self.frames_per_batch
        stage = "algo" if self.stage == 1 else "stage2"
        for key in ("total_frames", "checkpoint_every"):
            self.require(getattr(self, key) >= batch, key, f"at least one batch of {batch} frames "
                         f"({stage}.num_envs x{' algo.workers x' if self.stage == 1 else ''} {stage}.rollout_steps)")
        every = self.batches[1] * batch
        self.require(self.snapshot_every >= 0 and self.snapshot_every % every == 0, "snapshot_every",
                     f"0 (none) or a multiple of checkpoint_every ({every} frames after rounding)")
        self.require(self.eval_every >= 0, "eval_every", "0 (none) or env steps between held-out evaluations")
        self.require(self.eval_episodes >= 1, "eval_episodes", "at least 1 val-split episode")
        self.require(self.eval_video_steps >= 0, "eval_video_steps", "0 (no video) or the steps to record")
        # stage 2 collects in this process (stage2.num_envs x stage2.rollout_steps), in turn
        # with its updates or one batch ahead: other collection settings would be ignored
        # there, so they are refused by name
        for key, allowed in (("collector", STAGE2_COLLECTORS), ("workers", (1,))):
            value = getattr(self.algo, key)
            if self.stage == 2 and value not in allowed:
                raise ValueError(f"algo.{key}={value!r} does not apply to stage=2: stage 2 collects in this "
                                 f"process (algo.{key} one of {allowed}) with its own stage2.num_envs and "
                                 "stage2.rollout_steps; leave algo.workers out")
        self.require(self.stage == 1 or bool(self.stage1_checkpoint or self.init_from), "stage1_checkpoint",
                     "stage=2 needs stage1_checkpoint=PATH (a checkpoint file or a stage-1 run directory), "
                     "or init_from=a stage-2 run to fine-tune")

    @property
    def frames_per_batch(self) -> int:
        return self.algo.frames_per_batch if self.stage == 1 else self.stage2.frames_per_batch

    @property
    def batches(self) -> tuple[int, int]:
        """(batches in the run, batches per checkpoint segment), after rounding to whole batches."""
        per = self.frames_per_batch
        return max(math.ceil(self.total_frames / per), 1), max(self.checkpoint_every // per, 1)

    def to_dict(self) -> dict:
        """Builtin types only: what a checkpoint and the logs store."""
        return dataclasses.asdict(self)


@dataclass
class NoiseOverrides(CheckedConfig):
    """Evaluation-time noise for trained agents (the paper's Table 6); None: as trained."""

    section = "transforms"

    depth_noise: float | None = None  # Redwood noise multiplier
    bbox_noise: float | None = None  # std of detector-box noise, image fractions
    action_noise: float | None = None  # std of actuator noise, action units
    noise_seed: int | None = None

    def validate(self):
        for key in ("depth_noise", "bbox_noise", "action_noise", "noise_seed"):
            self.require(getattr(self, key) is None or getattr(self, key) >= 0, key, "None (as trained) or >= 0")

    def given(self) -> dict:
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


@dataclass
class EvalConfig(CheckedConfig):
    env: SimConfig = field(default_factory=lambda: SimConfig(split="test"))
    transforms: NoiseOverrides = field(default_factory=NoiseOverrides)  # trained agents: noise at evaluation
    agent: str = "heuristic"  # a name of sda.eval.agents.AGENTS
    checkpoints: list[str] = field(default_factory=list)  # trained agents: one run dir or file per seed
    seeds: list[int] = field(default_factory=lambda: [0])  # scripted agents: one run per seed
    episodes: int = 8  # evaluated episodes: ids 0 .. episodes-1 of env.split
    num_envs: int = 4  # sub-envs stepped as one batch
    hold_every: int = 0  # stage2: refresh z_hat every k steps; 0: as trained
    videos: list[int] = field(default_factory=list)  # episode ids to draw as top-down GIFs (first run)
    progress: bool = True  # a tqdm bar over episodes
    threads: int = 0  # torch/numba threads of this process; 0: the cores divided by the jobs sharing them

    def validate(self):
        self.require(self.episodes >= 1, "episodes", "at least 1")
        self.require(self.num_envs >= 1, "num_envs", "at least 1")
        self.require(self.hold_every >= 0, "hold_every", "0 (as trained) or a period >= 1 in steps")
        self.require(self.threads >= 0, "threads", "0 (automatic) or a number of threads")
        self.require(all(s >= 0 for s in self.seeds), "seeds", "non-negative integers")
        self.require(len(self.seeds) >= 1, "seeds", "at least one seed (scripted agents run once per seed)")
        self.require(all(0 <= v < self.episodes for v in self.videos), "videos",
                     f"ids of evaluated episodes, 0 to episodes - 1 = {self.episodes - 1}")
        check_memory("num_envs", min(self.num_envs, self.episodes))


def busy_cores(seconds: float = 0.25) -> float:
    """How many cores other processes keep busy, from ``/proc/stat`` over ``seconds``
    (0 where it cannot be read: not Linux)."""
    def sample():
        with open("/proc/stat") as f:
            ticks = [int(v) for v in f.readline().split()[1:9]]
        return sum(ticks), ticks[3] + ticks[4]  # all, idle + iowait

    try:
        (total0, idle0), _, (total1, idle1) = sample(), time.sleep(seconds), sample()
    except (OSError, ValueError, IndexError):
        return 0.0
    return (os.cpu_count() or 1) * (1 - (idle1 - idle0) / (total1 - total0)) if total1 > total0 else 0.0


def apply_threads(threads: int, jobs: int = 1) -> int:
    """Set this process's torch and numba threads: ``threads``, or for 0 the machine's cores
    divided by the ``jobs`` running beside each other (a Hydra launcher's ``n_jobs``), and
    no more than the cores other processes leave idle, at least 1. Two jobs that each take
    every core slow each other down many times over (their thread pools spin against each
    other), not two times. Returns the count set."""
    import numba
    import torch

    cores = os.cpu_count() or 1
    n = threads or max(cores // max(jobs, 1), 1)
    if not threads:
        idle = cores - busy_cores()
        if idle < n - 0.5:
            log.warning("%.1f of %d cores are busy with other processes: using %d thread(s) instead of %d "
                        "(threads=N sets the count)", cores - idle, cores, max(round(idle), 1), n)
            n = max(round(idle), 1)
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))  # first: it resets OpenMP's count
    torch.set_num_threads(n)
    return n


def launcher_jobs() -> int:
    """How many jobs the current Hydra launcher runs at once (1 outside a parallel launcher)."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return 1
    launcher = HydraConfig.get().launcher
    jobs = launcher.get("n_jobs", 1) if hasattr(launcher, "get") else 1
    return jobs if isinstance(jobs, int) and jobs > 0 else (os.cpu_count() or 1)


def register_configs():
    """The schemas, and every sweep file as the ``sweep`` group (``+sweep=NAME``): the sweeps
    live in their own folder, so they are stored here rather than found under ``conf/``."""
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainConfig)
    cs.store(name="eval_schema", node=EvalConfig)
    for path in sorted(config_dirs()[1].glob("*.yaml")):
        cs.store(group="sweep", name=path.stem, node=OmegaConf.load(path), package="_global_")


def unknown_keys(node: DictConfig, prefix: str = "") -> list[str]:
    """Keys of a composed node that its dataclass schema does not have. Hydra refuses a
    misspelt ``key=value``, but ``+key=value`` (and ``++key``) adds the key without the
    schema's check, and ``OmegaConf.to_object`` keeps it as a stray attribute that nothing
    reads: the run would go on as if it had not been typed."""
    schema = OmegaConf.get_type(node)
    if not dataclasses.is_dataclass(schema):
        return []  # a free-form dict field (algo.slurm): any key goes
    known = {f.name for f in dataclasses.fields(schema)}
    out = []
    for key in node.keys():
        path = f"{prefix}{key}"
        if key not in known:
            out.append(path)
        elif isinstance(node._get_node(key), DictConfig):
            out += unknown_keys(node[key], f"{path}.")
    return out


def checked_object(node: DictConfig):
    """``OmegaConf.to_object`` of a composed node, refusing any key its schema lacks."""
    unknown = unknown_keys(node)
    if unknown:
        raise ValueError(f"unknown config key(s) {unknown}: no such setting (a '+' adds a key without Hydra's "
                         "check, so a misspelt one would be ignored); `--cfg job` lists every key")
    return OmegaConf.to_object(node)


def train_config(node: DictConfig) -> TrainConfig:
    """The typed, validated training config of a composed Hydra node."""
    cfg = checked_object(node)
    total, per_segment = cfg.batches
    batch = cfg.frames_per_batch
    if total * batch != cfg.total_frames:
        log.warning("total_frames=%d is rounded up to %d batches of %d frames = %d frames", cfg.total_frames, total,
                    batch, total * batch)
    if per_segment * batch != cfg.checkpoint_every:
        log.warning("checkpoint_every=%d is rounded down to %d batches of %d frames = %d frames",
                    cfg.checkpoint_every, per_segment, batch, per_segment * batch)
    return cfg


def eval_config(node: DictConfig) -> EvalConfig:
    """The typed, validated evaluation config of a composed Hydra node."""
    return checked_object(node)
