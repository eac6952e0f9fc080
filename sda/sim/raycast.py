"""Egocentric depth by ray casting, GL-free.

Two engines return the same images:

* ``cast_depth_columns`` (default): an analytic caster for this world's geometry
  (floor plane, axis-aligned boxes standing on the floor, vertical capsules). Cameras
  are level (no pitch or roll), so every pixel of an image column shares one horizontal
  direction: the boxes are intersected once per column in 2D, sorted by distance, and
  each pixel only compares its height along that list. Compiled with numba; about ten
  times cheaper than ``mj_multiRay`` for the same rays.
* ``MujocoDepth``: ``mujoco.mj_multiRay`` on the compiled scene, the reference the
  tests check the column caster against pixel for pixel.

Depth is planar (distance along the optical axis, as Habitat's depth sensor reports),
in metres, clipped to ``max_depth``. Each pixel also carries what its ray hit (``HIT_*``),
which is what the humanoid detector reads.
"""

from __future__ import annotations

import math

import mujoco
import numba
import numpy as np

from sda.sim.config import CameraSpec

HIT_NONE = 0  # nothing within max_depth
HIT_FLOOR = 1
HIT_STATIC = 2  # walls and furniture
HIT_HUMANOID = 3  # humanoid k is HIT_HUMANOID + k


def pixel_slopes(width: int, height: int, hfov_deg: float):
    """Per-column lateral slope (left positive) and per-row vertical slope (up positive)
    of pixel centres, for a pinhole with square pixels and a forward component of 1."""
    tx = math.tan(math.radians(hfov_deg) / 2)
    ty = tx * height / width
    cols = -((np.arange(width) + 0.5) / width * 2 - 1) * tx
    rows = -((np.arange(height) + 0.5) / height * 2 - 1) * ty
    return cols, rows


def camera_poses(robot_pose: np.ndarray, cameras: list[CameraSpec]) -> np.ndarray:
    """World (x, y, z, yaw) of each camera for each robot pose: (E, K, 4)."""
    x, y, yaw = robot_pose[:, 0:1], robot_pose[:, 1:2], robot_pose[:, 2:3]
    fwd = np.array([c.forward for c in cameras])[None]
    lat = np.array([c.lateral for c in cameras])[None]
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.empty((len(robot_pose), len(cameras), 4))
    out[..., 0] = x + c * fwd - s * lat
    out[..., 1] = y + s * fwd + c * lat
    out[..., 2] = np.array([cam.height for cam in cameras])[None]
    out[..., 3] = yaw + np.radians([cam.yaw_deg for cam in cameras])[None]
    return out


def ray_directions(cam_yaw: float, cols: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """World direction of every pixel ray (H, W, 3), forward component 1 along the axis,
    so a hit distance along it is planar depth."""
    c, s = math.cos(cam_yaw), math.sin(cam_yaw)
    dirs = np.empty((len(rows), len(cols), 3))
    dirs[..., 0] = c - s * cols[None, :]
    dirs[..., 1] = s + c * cols[None, :]
    dirs[..., 2] = rows[:, None]
    return dirs


@numba.njit(cache=True, fastmath=False)
def cast_depth_columns(envs, boxes, box_start, humans, h_radius, h_zc, h_half, cam, cols, rows,
                       max_depth, depth_out, hit_out):
    """Render every camera of the envs listed in ``envs``.

    boxes (N, 5) all scenes' boxes stacked; env e owns rows box_start[e]:box_start[e+1].
    humans (E, M, 2) capsule centres; cam (E, K, 4) camera x, y, z, yaw.
    depth_out (E, K, H, W) float32 and hit_out (E, K, H, W) uint8 are filled in place.
    """
    n_cam = cam.shape[1]
    width, height = cols.shape[0], rows.shape[0]
    n_hum = humans.shape[1]
    max_boxes = 0
    for e in envs:
        max_boxes = max(max_boxes, box_start[e + 1] - box_start[e])
    t_near = np.empty(max_boxes)
    t_far = np.empty(max_boxes)
    top = np.empty(max_boxes)
    r2 = h_radius * h_radius
    for e in envs:
        b0, b1 = box_start[e], box_start[e + 1]
        for k in range(n_cam):
            ox, oy, oz, yaw = cam[e, k, 0], cam[e, k, 1], cam[e, k, 2], cam[e, k, 3]
            cy, sy = math.cos(yaw), math.sin(yaw)
            for c in range(width):
                dx = cy - sy * cols[c]
                dy = sy + cy * cols[c]
                # 2D slab test of every box against this column's ray; keep the hits
                # sorted by entry distance (insertion sort: a few dozen boxes).
                n = 0
                for b in range(b0, b1):
                    lo, hi = 0.0, max_depth
                    ok = True
                    for axis in range(2):
                        o = ox if axis == 0 else oy
                        d = dx if axis == 0 else dy
                        mn, mx = boxes[b, axis], boxes[b, axis + 2]
                        if abs(d) < 1e-12:
                            if o < mn or o > mx:
                                ok = False
                                break
                        else:
                            ta, tb = (mn - o) / d, (mx - o) / d
                            if ta > tb:
                                ta, tb = tb, ta
                            lo, hi = max(lo, ta), min(hi, tb)
                            if lo > hi:
                                ok = False
                                break
                    if not ok:
                        continue
                    p = n
                    while p > 0 and t_near[p - 1] > lo:
                        t_near[p], t_far[p], top[p] = t_near[p - 1], t_far[p - 1], top[p - 1]
                        p -= 1
                    t_near[p], t_far[p], top[p] = lo, hi, boxes[b, 4]
                    n += 1
                hum_hit = False
                for m in range(n_hum):
                    fx, fy = ox - humans[e, m, 0], oy - humans[e, m, 1]
                    a = dx * dx + dy * dy
                    bb = dx * fx + dy * fy
                    if bb * bb - a * (fx * fx + fy * fy - r2) >= 0.0:
                        hum_hit = True
                for r in range(height):
                    up = rows[r]
                    best = np.inf
                    what = HIT_NONE
                    if up < 0.0:
                        best = -oz / up
                        what = HIT_FLOOR
                    for q in range(n):
                        if t_near[q] >= best:
                            break
                        z = oz + up * t_near[q]
                        if z <= top[q]:
                            best, what = t_near[q], HIT_STATIC
                            break
                        if up < 0.0:
                            tt = (top[q] - oz) / up
                            if tt <= t_far[q] and tt < best:
                                best, what = tt, HIT_STATIC
                    if hum_hit:
                        for m in range(n_hum):
                            t = _ray_capsule(ox, oy, oz, dx, dy, up, humans[e, m, 0], humans[e, m, 1],
                                             h_zc, h_half, h_radius)
                            if t < best:
                                best, what = t, HIT_HUMANOID + m
                    if best > max_depth:
                        best, what = max_depth, HIT_NONE
                    depth_out[e, k, r, c] = best
                    hit_out[e, k, r, c] = what


@numba.njit(cache=True)
def _ray_capsule(ox, oy, oz, dx, dy, dz, cx, cy, zc, half, radius):
    """Distance along (dx, dy, dz) to a vertical capsule, inf if missed (origin outside)."""
    best = np.inf
    fx, fy = ox - cx, oy - cy
    a = dx * dx + dy * dy
    b = dx * fx + dy * fy
    disc = b * b - a * (fx * fx + fy * fy - radius * radius)
    if disc >= 0.0 and a > 0.0:
        t = (-b - math.sqrt(disc)) / a
        z = oz + t * dz
        if t > 0.0 and zc - half <= z <= zc + half:
            best = t
    for sign in (-1.0, 1.0):
        fz = oz - (zc + sign * half)
        a3 = a + dz * dz
        b3 = b + dz * fz
        disc = b3 * b3 - a3 * (fx * fx + fy * fy + fz * fz - radius * radius)
        if disc >= 0.0:
            t = (-b3 - math.sqrt(disc)) / a3
            if 0.0 < t < best:
                best = t
    return best


class MujocoDepth:
    """Reference engine: ``mj_multiRay`` on a compiled scene (any camera, exact)."""

    def __init__(self, model: mujoco.MjModel, geom_hit: np.ndarray, robot_body: int):
        self.model = model
        self.geom_hit = geom_hit  # geom id -> HIT_* code
        self.robot_body = robot_body

    def render(self, data: mujoco.MjData, cam_pose, cols, rows, max_depth):
        dirs = ray_directions(cam_pose[3], cols, rows).reshape(-1, 3)
        n = len(dirs)
        geom = np.zeros(n, dtype=np.int32)
        dist = np.zeros(n, dtype=np.float64)
        pnt = np.array(cam_pose[:3], dtype=np.float64)
        mujoco.mj_multiRay(self.model, data, pnt, dirs.ravel(), None, 1, self.robot_body,
                           geom, dist, None, n, max_depth)
        hit = np.where(geom >= 0, self.geom_hit[np.maximum(geom, 0)], HIT_NONE)
        miss = (geom < 0) | (dist > max_depth)
        dist = np.where(miss, max_depth, dist)
        hit = np.where(miss, HIT_NONE, hit)
        shape = (len(rows), len(cols))
        return dist.reshape(shape).astype(np.float32), hit.reshape(shape).astype(np.uint8)
