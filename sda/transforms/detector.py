"""Humanoid detector: a bounding box of the target humanoid from per-pixel hit ids.

The simulator labels every depth pixel with what its ray hit; the target humanoid is
``HIT_HUMANOID`` (other humanoids are ``HIT_HUMANOID + k`` and are not the target). The
box is ``[x1, y1, x2, y2, visible]`` per camera, in image fractions: x1 = first column /
W, x2 = (last column + 1) / W, likewise for rows; all zeros when no pixel shows the
target. Stateless, so a reset only recomputes it.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite
from torchrl.envs.transforms import Transform

from sda.sim.raycast import HIT_HUMANOID


def target_bbox(hit_id: torch.Tensor, target: int = HIT_HUMANOID) -> torch.Tensor:
    """(..., H, W) hit ids -> (..., 5) boxes ``[x1, y1, x2, y2, visible]``."""
    mask = hit_id == target
    height, width = mask.shape[-2:]
    rows, cols = mask.any(-1), mask.any(-2)
    visible = rows.any(-1)
    first = lambda m: m.float().argmax(-1)  # noqa: E731  (argmax returns the first maximum)
    last = lambda m: m.shape[-1] - 1 - m.flip(-1).float().argmax(-1)  # noqa: E731
    box = torch.stack([first(cols) / width, first(rows) / height,
                       (last(cols) + 1) / width, (last(rows) + 1) / height, torch.ones_like(visible, dtype=torch.float32)],
                      dim=-1)
    return torch.where(visible[..., None], box, torch.zeros_like(box))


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
