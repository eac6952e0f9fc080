"""PPO and logging hyper-parameters (Hydra schema groups ``algo`` and ``logger``)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class PPOConfig:
    num_envs: int = 32  # sub-envs per collector worker, stepped as one batch
    workers: int = 1  # collector processes; > 1 uses MultiSyncCollector
    rollout_steps: int = 64  # steps per sub-env per batch: frames_per_batch = envs * workers * steps
    epochs: int = 2
    minibatches: int = 2  # each a set of whole sub-env sequences (the LSTM needs them)
    lr: float = 2.5e-4
    anneal_lr: bool = False
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coef: float = 0.01
    critic_coef: float = 0.5
    max_grad_norm: float = 0.5
    reward_scale: float = 0.1  # rewards seen by PPO (not the logged returns) are multiplied by this

    @property
    def frames_per_batch(self) -> int:
        return self.num_envs * self.workers * self.rollout_steps

    def validate(self) -> "PPOConfig":
        for key in ("num_envs", "workers", "rollout_steps", "epochs", "minibatches"):
            if getattr(self, key) < 1:
                raise ValueError(f"algo config: {key}={getattr(self, key)} is invalid: must be >= 1")
        if (self.num_envs * self.workers) % self.minibatches:
            raise ValueError(f"algo config: minibatches={self.minibatches} must divide the "
                             f"{self.num_envs * self.workers} sub-env sequences of a batch")
        for key in ("lr", "gamma", "lmbda", "clip_epsilon", "max_grad_norm", "reward_scale"):
            if getattr(self, key) <= 0:
                raise ValueError(f"algo config: {key}={getattr(self, key)} is invalid: must be > 0")
        return self


@dataclass
class LoggerConfig:
    backends: list[str] = field(default_factory=lambda: ["csv", "wandb"])
    project: str = "sda"
    wandb_mode: str = "offline"  # offline by default: no account or network needed
    progress: bool = True  # a tqdm bar with frames/s and ETA


@dataclass
class Stage2Config:
    """The adapter and its supervised training (stage 2)."""

    history: int = 20  # N: steps of perception features and actions the adapter sees
    width: int = 128
    depth: int = 2
    act_with: str = "z_hat"  # deploy with the adapter's latent (DAgger); "z": with the true one
    hold_every: int = 1  # refresh the adapter's latent every k steps
    num_envs: int = 32
    rollout_steps: int = 32
    buffer_size: int = 50_000  # (history, z) samples, kept on disk (LazyMemmapStorage)
    batch_size: int = 512
    updates_per_batch: int = 8
    lr: float = 1e-3
    heldout_steps: int = 128  # steps of val-split episodes scored at each checkpoint

    @property
    def frames_per_batch(self) -> int:
        return self.num_envs * self.rollout_steps

    def validate(self) -> "Stage2Config":
        for key in ("history", "width", "depth", "hold_every", "num_envs", "rollout_steps", "buffer_size",
                    "batch_size", "updates_per_batch", "heldout_steps"):
            if getattr(self, key) < 1:
                raise ValueError(f"stage2 config: {key}={getattr(self, key)} is invalid: must be >= 1")
        if self.act_with not in ("z_hat", "z"):
            raise ValueError(f"stage2 config: act_with={self.act_with!r} is invalid: 'z_hat' or 'z'")
        if self.lr <= 0:
            raise ValueError(f"stage2 config: lr={self.lr} is invalid: must be > 0")
        return self
