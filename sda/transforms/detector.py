"""Humanoid detector: a bounding box of the target humanoid from per-pixel hit ids.

The box is ``[x1, y1, x2, y2, visible]`` per camera, in image fractions, all zeros when
no pixel shows the target (``sda.sim.detector`` computes it on the CPU and says how).
Stateless, so a reset only recomputes it.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite
from torchrl.envs.transforms import Transform

from sda.sim.detector import target_boxes
from sda.sim.raycast import HIT_HUMANOID


def target_bbox(hit_id: torch.Tensor, target: int = HIT_HUMANOID) -> torch.Tensor:
    """(..., H, W) hit ids -> (..., 5) boxes ``[x1, y1, x2, y2, visible]``.

    On the CPU a compiled loop does it in one pass (a dozen small torch ops cost more than
    the whole image scan); elsewhere the same result comes from torch ops.
    """
    if hit_id.device.type == "cpu":
        return torch.from_numpy(target_boxes(hit_id.numpy(), target))
    return _bbox_torch(hit_id, target)


def _bbox_torch(hit_id: torch.Tensor, target: int) -> torch.Tensor:
    mask = hit_id == target
    height, width = mask.shape[-2:]
    rows, cols = mask.any(-1), mask.any(-2)
    r = torch.arange(height, device=mask.device)
    c = torch.arange(width, device=mask.device)
    y1 = torch.where(rows, r, height).amin(-1)
    y2 = torch.where(rows, r, -1).amax(-1) + 1
    x1 = torch.where(cols, c, width).amin(-1)
    x2 = torch.where(cols, c, -1).amax(-1) + 1
    visible = y2 > 0
    scale = torch.tensor([width, height, width, height], dtype=torch.float32, device=mask.device)
    box = torch.cat([torch.stack([x1, y1, x2, y2], -1) / scale, visible[..., None].float()], -1)
    return box * visible[..., None]


class HumanoidDetector(Transform):
    """Adds ``out_key`` (…, cameras, 5) boxes and optionally ``mask_key`` (…, cameras, H, W)."""

    def __init__(self, in_key="hit_id", out_key="bbox", mask_key=None, target: int = HIT_HUMANOID):
        out_keys = [out_key] + ([mask_key] if mask_key else [])
        super().__init__(in_keys=[in_key], out_keys=out_keys)
        self.mask_key = mask_key
        self.target = target

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        hit = next_tensordict.get(self.in_keys[0])
        next_tensordict.set(self.out_keys[0], target_bbox(hit, self.target))
        if self.mask_key:
            next_tensordict.set(self.mask_key, (hit == self.target).float())
        return next_tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Apply outside an env too (to stored data, or in a replay buffer)."""
        return self._call(tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        hit_spec = observation_spec[self.in_keys[0]]
        shape = hit_spec.shape[:-2] + (5,)
        observation_spec[self.out_keys[0]] = Bounded(0.0, 1.0, shape, dtype=torch.float32, device=hit_spec.device)
        if self.mask_key:
            observation_spec[self.mask_key] = Bounded(0.0, 1.0, hit_spec.shape, dtype=torch.float32,
                                                      device=hit_spec.device)
        return observation_spec
