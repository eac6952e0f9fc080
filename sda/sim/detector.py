"""The humanoid detector's boxes from the simulator's per-pixel hit ids (numpy, no torch).

The simulator labels every depth pixel with what its ray hit; the target humanoid is
``HIT_HUMANOID`` (other humanoids are ``HIT_HUMANOID + k`` and are not the target). A box
is ``[x1, y1, x2, y2, visible]`` per camera, in image fractions: x1 = first column / W,
x2 = (last column + 1) / W, likewise for rows; all zeros when no pixel shows the target.
The TorchRL transform (``sda.transforms.detector``) and the SB3 vector env both use it.
"""

from __future__ import annotations

import numba
import numpy as np

from sda.sim.raycast import HIT_HUMANOID

BOX_SIZE = 5  # numbers per camera: x1, y1, x2, y2, visible


def target_boxes(hit_id: np.ndarray, target: int = HIT_HUMANOID) -> np.ndarray:
    """(..., H, W) hit ids -> (..., 5) float32 boxes ``[x1, y1, x2, y2, visible]``."""
    flat = np.ascontiguousarray(hit_id).reshape(-1, *hit_id.shape[-2:])
    return _bbox_loop(flat, target).reshape(hit_id.shape[:-2] + (BOX_SIZE,))


@numba.njit(cache=True)
def _bbox_loop(hit, target):
    """One pass over each image (a dozen small array ops per image cost more than the scan)."""
    n, height, width = hit.shape
    out = np.zeros((n, BOX_SIZE), dtype=np.float32)
    for i in range(n):
        x1, y1, x2, y2 = width, height, -1, -1
        for r in range(height):
            for c in range(width):
                if hit[i, r, c] == target:
                    x1, x2 = min(x1, c), max(x2, c)
                    y1, y2 = min(y1, r), max(y2, r)
        if x2 >= 0:
            out[i, 0], out[i, 1] = x1 / width, y1 / height
            out[i, 2], out[i, 3] = (x2 + 1) / width, (y2 + 1) / height
            out[i, 4] = 1.0
    return out
