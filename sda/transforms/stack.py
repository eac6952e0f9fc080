"""The perception pipeline as one composition of transforms, chosen by config.

Every experiment of the paper is a different ``TransformsConfig`` over the same batched
env: the privileged trajectory length (1/5/20/50) and frame, the adapter's action
history, noise for the robustness tables. Order matters and is fixed here: sensor noise
acts on raw readings, the detector reads the (noise-free) hit ids and its boxes then get
their own noise, normalisation comes last.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torchrl.envs import Compose, InitTracker, ObservationNorm, RewardScaling, RewardSum, StepCounter, TransformedEnv

from sda.config_checks import CheckedConfig
from sda.envs.torchrl_env import SocialNavTorchEnv
from sda.sim.config import SimConfig
from sda.transforms.detector import HumanoidDetector
from sda.transforms.history import FRAMES, WINDOWS, PreviousAction, action_history, trajectory_buffer
from sda.transforms.noise import ActuatorNoise, BoxNoise, RedwoodDepthNoise, SeededTransform


@dataclass
class TransformsConfig(CheckedConfig):
    section = "transforms"

    detector_mask: bool = False  # also emit the target's pixel mask as "human_mask"
    traj_length: int = 20  # humanoid positions (steps) in "human_traj"; 0: no trajectory
    traj_frame: str = "world"  # "world": absolute xy (the paper); "robot": in the robot's current frame
    traj_window: str = "previous"  # "previous": e_{t-N..t-1} (the paper); "current": e_{t-N+1..t}
    action_history: int = 0  # previous actions (steps) in "action_history"; 0: none (stage 2 sets it)
    depth_noise: float = 0.0  # Redwood noise multiplier; 0: off
    bbox_noise: float = 0.0  # std of detector-box noise (image fractions); 0: off
    action_noise: float = 0.0  # std of actuator noise (action units); 0: off
    noise_seed: int = 0  # seeds the three noise streams (each its own offset)
    normalize_depth: bool = True  # depth / max_depth, into [0, 1]

    def validate(self):
        for key in ("traj_length", "action_history", "noise_seed"):
            self.require(getattr(self, key) >= 0, key, "must be >= 0")
        self.require(self.traj_frame in FRAMES, "traj_frame", f"one of {FRAMES}")
        self.require(self.traj_window in WINDOWS, "traj_window", f"one of {WINDOWS}")
        for key in ("depth_noise", "bbox_noise", "action_noise"):
            self.require(getattr(self, key) >= 0, key, "must be >= 0")


def build_transforms(cfg: TransformsConfig, sim: SimConfig) -> Compose:
    seed = cfg.noise_seed
    parts = []
    if cfg.action_noise > 0:
        parts.append(ActuatorNoise(cfg.action_noise, seed=seed + 2))
    if cfg.depth_noise > 0:
        parts.append(RedwoodDepthNoise(cfg.depth_noise, seed=seed))
    parts.append(HumanoidDetector(mask_key="human_mask" if cfg.detector_mask else None))
    if cfg.bbox_noise > 0:
        parts.append(BoxNoise(cfg.bbox_noise, seed=seed + 1))
    if cfg.traj_length > 0:
        parts += trajectory_buffer(cfg.traj_length, cfg.traj_frame, cfg.traj_window)
    parts.append(PreviousAction())
    if cfg.action_history > 0:
        parts.append(action_history(cfg.action_history))
    if cfg.normalize_depth:
        parts.append(ObservationNorm(loc=0.0, scale=1.0 / sim.max_depth, in_keys=["depth"], standard_normal=False))
    parts += [InitTracker(), StepCounter(), RewardSum()]
    return Compose(*parts)


def map_leaves(data, leaf: type, change):
    """``change`` applied to every ``leaf`` instance anywhere in nested dicts and lists
    (everything else kept as it is)."""
    if isinstance(data, leaf):
        return change(data)
    if isinstance(data, dict):
        return {k: map_leaves(v, leaf, change) for k, v in data.items()}
    if isinstance(data, list):
        return [map_leaves(v, leaf, change) for v in data]
    return data


def arrays_to_tensors(data):
    """numpy arrays -> torch tensors, anywhere in nested dicts and lists (plain data kept)."""
    return map_leaves(data, np.ndarray, lambda a: torch.from_numpy(a.copy()))


def tensors_to_arrays(data):
    """The inverse of ``arrays_to_tensors``."""
    return map_leaves(data, torch.Tensor, lambda t: t.numpy())


class SocialNavStack(TransformedEnv):
    """The batched env under its transform stack; ``set_seed`` also reseeds the noise
    transforms (TorchRL's ``TransformedEnv.set_seed`` reaches only the base env)."""

    def run_state(self) -> dict:
        """What of this env lives on between two steps besides the tensordict a collector
        carries: the simulator's state (``SocialNavSim.state``: arrays, physics, humanoids,
        task counters, episode streams), the transforms' buffers and the noise streams, as
        tensors and plain data (``torch.load(weights_only=True)`` reads it: nothing a file
        holds is unpickled as an object). An interrupted training saves it so that it
        continues mid-segment exactly where it stopped (``load_run_state``)."""
        return {"sim": arrays_to_tensors(self.base_env.sim.state()), "queue": self.base_env._queue,
                "transforms": self.transform.state_dict(),
                "generators": [t.generator.get_state() for t in self.transform if isinstance(t, SeededTransform)]}

    def load_run_state(self, state: dict):
        self.base_env.sim.load_state(tensors_to_arrays(state["sim"]))
        self.base_env._queue = state["queue"]
        self.transform.load_state_dict(state["transforms"])
        seeded = [t for t in self.transform if isinstance(t, SeededTransform)]
        for transform, generator_state in zip(seeded, state["generators"], strict=True):
            transform.generator.set_state(generator_state)

    def set_seed(self, seed: int | None = None, static_seed: bool = False):
        if seed is not None:
            for t in self.transform:
                if isinstance(t, SeededTransform):
                    t.reseed(seed)
        return super().set_seed(seed, static_seed=static_seed)


def make_env(num_envs: int, sim: SimConfig, transforms: TransformsConfig, seed: int = 0, device="cpu",
             primers=(), reward_scale: float = 1.0) -> TransformedEnv:
    """The batched env with the configured transform stack.

    ``primers`` (a policy's recurrent-state primers) are appended, cloned, after it.
    ``reward_scale`` multiplies the reward after the stack's ``RewardSum``, so logged
    returns keep their units while a critic learns values of order one.
    """
    base = SocialNavTorchEnv(sim, num_envs, seed=seed, device=device)
    env = SocialNavStack(base, build_transforms(transforms, sim))
    for primer in primers:
        env.append_transform(primer.clone())
    if reward_scale != 1.0:
        env.append_transform(RewardScaling(loc=0.0, scale=reward_scale))
    return env
