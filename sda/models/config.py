"""Model hyper-parameters (a Hydra schema group: ``model``)."""

from __future__ import annotations

from dataclasses import dataclass

PRIVILEGED = ("none", "hgps", "traj", "hgps_traj")
TRAJ_ENCODERS = ("mlp", "transformer")
CORES = ("lstm", "gru")


@dataclass
class ModelConfig:
    privileged: str = "traj"  # what the stage-1 policy gets beyond its sensors
    traj_encoder: str = "mlp"
    latent_dim: int = 128  # size of z
    traj_hidden: int = 256
    cnn_channels: int = 8  # first conv width; the second is twice that
    perception_dim: int = 128
    core: str = "lstm"
    hidden_size: int = 256
    proximity: bool = False  # Baseline + Proximity: auxiliary risk and compass heads
    proximity_coef: float = 0.1

    def validate(self) -> "ModelConfig":
        def need(ok, key, what):
            if not ok:
                raise ValueError(f"model config: {key}={getattr(self, key)!r} is invalid: {what}")

        need(self.privileged in PRIVILEGED, "privileged", f"one of {PRIVILEGED}")
        need(self.traj_encoder in TRAJ_ENCODERS, "traj_encoder", f"one of {TRAJ_ENCODERS}")
        need(self.core in CORES, "core", f"one of {CORES}")
        for key in ("latent_dim", "traj_hidden", "cnn_channels", "perception_dim", "hidden_size"):
            need(getattr(self, key) >= 1, key, "must be positive")
        need(self.proximity_coef >= 0, "proximity_coef", "must be >= 0")
        return self

    @property
    def uses_traj(self) -> bool:
        return self.privileged in ("traj", "hgps_traj")

    @property
    def uses_hgps(self) -> bool:
        return self.privileged in ("hgps", "hgps_traj")
