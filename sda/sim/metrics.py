"""Episode metrics of the social-navigation task, as the paper's appendix defines them.

Everything is computed at episode end from the per-step record, by pure functions, so
hand-made episodes test them directly. Steps are counted from 1 (the state after the
first action). Where the paper is ambiguous we follow Habitat 3.0's ``SocialNavStats``:

* *found* at step t: Euclidean robot-humanoid distance in [follow_min, follow_max] and
  the robot facing the humanoid (cos of the angle between heading and the direction to
  the humanoid above ``facing_cos``). S = 1 if found at any step.
* first-encounter step p: first step found; ``max_steps`` when never found (as Habitat).
* oracle steps l: the first step t at which a robot that knew the humanoid's trajectory
  and the map, moving at full speed along the geodesic from its start, could be within
  ``follow_max`` of the humanoid's position at t (turning is free). It never exceeds p.
  l = ``max_steps`` when no such step exists in the episode.
* SPS = S * l / max(l, p).
* w: number of found steps (in band and facing; not necessarily consecutive).
  F = w / max(E - l, w), with E = ``max_steps`` also for episodes ended early.
* BYR: fraction of steps with a backup (humanoid within ``backup_yield_distance`` and
  forward speed < 0) or a yield (within that distance and |speed| < ``yield_speed``).
  Speed is the robot's measured speed along its heading, not the commanded one.
* TD: mean distance over the episode's steps. FD: mean distance over the steps from
  the first encounter on; NaN when never found (there is no following to measure).
* CR = 1 if the episode ended in a collision. ES = S and w >= ``success_follow_steps``;
  a collision does not void it (the paper's Table 1 has rows with ES + CR > 1, and
  Habitat's ``nav_seek_success`` only counts follow steps: a collision just ends the
  episode).
"""

from __future__ import annotations

import math

import numpy as np

PAPER_METRICS = ("S", "SPS", "F", "CR", "ES")  # the paper's Table 1 columns (CR: lower is better)
METRIC_NAMES = ("S", "SPS", "F", "CR", "BYR", "TD", "FD", "ES",
                "first_encounter_step", "oracle_steps", "follow_steps", "episode_steps")

# Ground-truth behaviour of each step (the paper's latent analysis, Sec. 4.2):
FIND, SEEK, FOLLOW, LOST = 0, 1, 2, 3
BEHAVIOURS = ("Find", "Seek", "Follow", "Lost")


def behaviour_labels(visible: np.ndarray, seen_before: np.ndarray, in_band: np.ndarray) -> np.ndarray:
    """The paper's behaviour stages (Sec. 4.2). Find: the humanoid was never seen yet.
    Seek: seen, outside the 1-2 m band (in view or not: the robot has to close in again).
    Follow: in view and in the band. Lost: seen before, out of view now, but still in the
    band (the robot has to turn to reacquire it). ``seen_before`` includes this step."""
    label = np.where(in_band, np.where(visible, FOLLOW, LOST), SEEK)
    return np.where(seen_before, label, FIND).astype(np.int64)


def oracle_steps(geodesic_to_human: np.ndarray, step_length: float, reach: float, max_steps: int) -> int:
    """First step t (1-based) with ceil(max(g_t - reach, 0) / step_length) <= t."""
    needed = np.ceil(np.maximum(geodesic_to_human - reach, 0.0) / step_length - 1e-9)
    t = np.arange(1, len(geodesic_to_human) + 1)
    ok = np.nonzero(needed <= t)[0]
    return int(t[ok[0]]) if len(ok) else int(max_steps)


def episode_metrics(found: np.ndarray, distance: np.ndarray, forward_speed: np.ndarray,
                    collided: bool, oracle: int, cfg) -> dict:
    """Metrics of one episode from its per-step record (arrays of equal length T)."""
    found = np.asarray(found, dtype=bool)
    distance = np.asarray(distance, dtype=np.float64)
    speed = np.asarray(forward_speed, dtype=np.float64)
    steps = len(found)
    hits = np.nonzero(found)[0]
    success = len(hits) > 0
    first = int(hits[0]) + 1 if success else int(cfg.max_steps)
    oracle = min(int(oracle), first) if success else int(oracle)
    w = int(found.sum())
    near = distance <= cfg.backup_yield_distance
    backup = near & (speed < 0)
    yielding = near & ~backup & (np.abs(speed) < cfg.yield_speed)
    return {
        "S": float(success),
        "SPS": float(success) * oracle / max(oracle, first),
        "F": w / max(cfg.max_steps - oracle, w) if w > 0 else 0.0,
        "CR": float(collided),
        "BYR": float((backup | yielding).mean()) if steps else 0.0,
        "TD": float(distance.mean()) if steps else math.nan,
        "FD": float(distance[first - 1:].mean()) if success else math.nan,
        "ES": float(success and w >= cfg.success_follow_steps),
        "first_encounter_step": float(first),
        "oracle_steps": float(oracle),
        "follow_steps": float(w),
        "episode_steps": float(steps),
    }
