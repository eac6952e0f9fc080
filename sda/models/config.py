"""Model hyper-parameters (Hydra schema groups ``model`` and ``stage2``) and the
observation shapes the networks are sized from."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from torchrl.data import Composite, TensorSpec

from sda.config_checks import CheckedConfig
from sda.models.encoders import CORES, DETECTORS, PERCEPTION, PRECISIONS, TRAJ_ENCODERS
from sda.sim.detector import BOX_SIZE

if TYPE_CHECKING:
    from sda.transforms.stack import TransformsConfig

# What the stage-1 policy gets beyond its sensors: row name -> (the inputs its input layer
# concatenates after the sensors, in that order; what the latent z = mu(.) encodes).
# "hgps" and "hgps_traj" feed hGPS raw (the paper's Baseline rows); the "_latent" rows
# encode it into z (the paper's Table 2 hGPS_A rows), so stage 2 can adapt them.
PRIVILEGED = {
    "none": ((), ()),
    "hgps": (("hgps",), ()),
    "traj": (("z",), ("human_traj",)),
    "hgps_traj": (("z", "hgps"), ("human_traj",)),
    "hgps_latent": (("z",), ("hgps",)),
    "hgps_traj_latent": (("z",), ("human_traj", "hgps")),
}
# model.action_dist; the heads: sda.models.policy.ACTION_HEADS (declared here, below policy.py,
# so the schema checks a name without building a network)
ACTION_DISTS = ("tanh_normal", "habitat")
# Observation keys that carry privileged information (the simulator's ground truth): no
# deployed (stage-2) policy may read one of them.
PRIVILEGED_KEYS = ("hgps", "human_pos", "human_traj", "robot_pose")


@dataclass
class ModelConfig(CheckedConfig):
    section = "model"

    privileged: str = "traj"  # a key of PRIVILEGED: what the stage-1 policy gets beyond its sensors
    traj_encoder: str = "mlp"  # mu: a key of sda.models.encoders.TRAJ_ENCODERS
    latent_dim: int = 128  # size of z
    traj_hidden: int = 256  # hidden width of mu
    perception: str = "small"  # the depth encoder: a key of sda.models.encoders.PERCEPTION
    cnn_channels: int = 4  # first conv width; each later stage doubles it (the study's runs: 8; Habitat's: 32)
    perception_dim: int = 128  # perception feature size (also what the stage-2 adapter sees)
    # dtype the perception CNN computes in: a key of sda.models.encoders.PRECISIONS ("auto":
    # bfloat16 where it is native and measured faster (AMX / AVX512-BF16 CPUs, CUDA), else
    # float32; see encoders.native_bfloat16_cpu;
    # "bfloat16": autocast, ~1.3x faster PPO updates on CPUs with AMX; weights stay float32)
    cnn_precision: str = "auto"
    detector: str = "boxes"  # a name of sda.models.encoders.DETECTORS: box numbers, or Habitat's box image
    # the action distribution: a key of sda.models.policy.ACTION_HEADS ("tanh_normal", ours:
    # a TanhNormal with a state-dependent scale; "habitat": habitat-baselines' GaussianNet)
    action_dist: str = "tanh_normal"
    core: str = "lstm"  # the recurrent core: a key of sda.models.encoders.CORES
    hidden_size: int = 256  # width of the fused inputs and of the recurrent state
    core_layers: int = 1  # stacked recurrent layers (Habitat's social-nav policy: 2 LSTM layers of 512)
    proximity: bool = False  # Baseline + Proximity: auxiliary risk and compass heads
    proximity_coef: float = 0.1  # weight of the proximity loss in the PPO loss

    def validate(self):
        self.require(self.privileged in PRIVILEGED, "privileged", f"one of {sorted(PRIVILEGED)}")
        self.require(self.traj_encoder in TRAJ_ENCODERS, "traj_encoder", f"one of {sorted(TRAJ_ENCODERS)}")
        self.require(self.core in CORES, "core", f"one of {sorted(CORES)}")
        self.require(self.perception in PERCEPTION, "perception", f"one of {sorted(PERCEPTION)}")
        self.require(self.cnn_precision in PRECISIONS, "cnn_precision", f"one of {sorted(PRECISIONS)}")
        self.require(self.detector in DETECTORS, "detector", f"one of {DETECTORS}")
        self.require(self.action_dist in ACTION_DISTS, "action_dist", f"one of {ACTION_DISTS}")
        for key in ("latent_dim", "traj_hidden", "cnn_channels", "perception_dim", "hidden_size", "core_layers"):
            self.require(getattr(self, key) >= 1, key, "must be positive")
        self.require(self.proximity_coef >= 0, "proximity_coef", "must be >= 0")

    @property
    def privileged_inputs(self) -> tuple[str, ...]:
        """The privileged keys the policy's input layer reads ("z": the latent)."""
        return PRIVILEGED[self.privileged][0]

    @property
    def latent_inputs(self) -> tuple[str, ...]:
        """The privileged observation keys mu encodes into z (empty: no latent)."""
        return PRIVILEGED[self.privileged][1]


ACT_WITH = ("z_hat", "z")
LATENT_LOSSES = ("mse", "relative")  # sda/train/stage2.py: LOSSES
HISTORY_INPUTS = ("perception", "bbox")  # sda/models/stage2.py: HISTORY_FEATURES


@dataclass
class Stage2Config(CheckedConfig):
    """The adapter psi and its supervised training (stage 2)."""

    section = "stage2"

    history: int = 20  # N: steps of perception features and actions the adapter sees
    # what psi sees of each of those steps: the frozen stage-1 perception features (the
    # paper's x), and optionally the raw detector boxes ("bbox"; not the paper's)
    history_inputs: list[str] = field(default_factory=lambda: ["perception"])
    width: int = 128  # mixer width
    depth: int = 2  # mixer blocks
    # dtype psi computes in: a key of sda.models.encoders.PRECISIONS ("bfloat16": autocast,
    # ~1.45x faster adapter updates on CPUs with AMX; its weights and loss stay float32)
    adapter_precision: str = "auto"
    act_with: str = "z_hat"  # deploy with the adapter's latent (DAgger); "z": with the true one
    hold_every: int = 1  # refresh the adapter's latent every k steps
    num_envs: int = 64  # sub-envs collecting data (the study's stage-2 runs: 32)
    rollout_steps: int = 32  # steps per sub-env per batch
    buffer_size: int = 50_000  # (history, z) samples, kept on disk (LazyMemmapStorage)
    batch_size: int = 512  # samples per adapter update
    # adapter updates per collected batch: 4 (each sample replayed about once at 64 x 32); the
    # committed stage-2 runs used 8 (their sweeps and preset pin it): 4 trains 1.22x the frames/s,
    # held-out latent MSE not significantly different (docs/benchmarks.md)
    updates_per_batch: int = 4
    lr: float = 1e-3  # Adam learning rate of the adapter
    loss: str = "mse"  # "mse" (the paper) or "relative": each sample's squared error over |z|^2
    expert_share: float = 0.0  # DAgger's beta: share of collection sub-envs acting with the true z (paper: 0)
    heldout_steps: int = 128  # steps of val-split episodes scored at each checkpoint
    heldout_envs: int = 32  # sub-envs of that scoring (fixed episodes, whatever num_envs is)

    @property
    def frames_per_batch(self) -> int:
        return self.num_envs * self.rollout_steps

    def env_transforms(self, transforms: TransformsConfig) -> TransformsConfig:
        """The transforms a stage-2 env runs, and its checkpoints record: the stage-1 run's,
        with an action history of ``history`` steps for psi."""
        return replace(transforms, action_history=self.history)

    def validate(self):
        for key in ("history", "width", "depth", "hold_every", "num_envs", "rollout_steps", "buffer_size",
                    "batch_size", "updates_per_batch", "heldout_steps", "heldout_envs"):
            self.require(getattr(self, key) >= 1, key, "must be >= 1")
        self.require(self.act_with in ACT_WITH, "act_with", f"one of {ACT_WITH}")
        self.require(self.adapter_precision in PRECISIONS, "adapter_precision", f"one of {sorted(PRECISIONS)}")
        self.require(self.lr > 0, "lr", "must be > 0")
        self.require(self.loss in LATENT_LOSSES, "loss", f"one of {LATENT_LOSSES}")
        inputs = self.history_inputs
        self.require(len(inputs) >= 1 and set(inputs) <= set(HISTORY_INPUTS) and len(set(inputs)) == len(inputs),
                     "history_inputs", f"a non-empty list of distinct names from {HISTORY_INPUTS}")
        self.require(0 <= self.expert_share < 1, "expert_share", "in [0, 1): some sub-envs must act with z_hat")


@dataclass(frozen=True)
class ObsShape:
    """What the networks must know about the observations, read off the env's specs."""

    cameras: int
    height: int
    width: int
    traj_length: int  # 0: the env gives no trajectory
    boxes: int = BOX_SIZE  # numbers per camera in "bbox"
    action_dim: int = 2

    @classmethod
    def from_specs(cls, observation_spec: Composite, action_spec: TensorSpec) -> ObsShape:
        """The shapes of a (transformed) env's specs, as TorchRL's ``make_ppo_models`` reads
        them; the batch dimensions of a batched env are dropped."""
        depth = observation_spec["depth"].shape
        traj = observation_spec["human_traj"].shape[-1] // 2 if "human_traj" in observation_spec.keys() else 0
        return cls(cameras=depth[-3], height=depth[-2], width=depth[-1], traj_length=traj,
                   boxes=observation_spec["bbox"].shape[-1], action_dim=action_spec.shape[-1])
