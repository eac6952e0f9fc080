"""Kinematic humanoids that walk between random goals along shortest paths.

Each humanoid follows the waypoints of a geodesic path at its current speed, may pause
on arrival, then picks a new goal. Speed modes follow the paper's appendix: ``constant``
(``human_speed``), ``half`` (half of it) and ``random`` (a new speed factor in [0.2, 1]
at random moments).

Avoidance seam: the walker computes each humanoid's *preferred* velocity (straight to its
next waypoint) and hands it, with an ``AvoidanceContext`` (everything ORCA needs: every
humanoid's position, the robot's position and velocity, each env's obstacle boxes), to
``avoidance(preferred, context)``, which returns the velocities to walk with. Without
one, humanoids ignore the robot. A humanoid has reached its waypoint once it is within
``waypoint_radius`` of it (an avoiding walker rarely lands on it exactly).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sda.sim.config import SimConfig

MAX_WAYPOINTS = 64
MIN_GOAL_DISTANCE = 2.0
ARRIVAL_ROUNDING = 1e-6  # metres: a walker that steps onto its waypoint lands within float rounding of it


@dataclass
class AvoidanceContext:
    """The state an avoidance model sees, for all envs at once (leading axis: env index)."""

    positions: np.ndarray  # (E, H, 2) humanoid positions, metres
    velocities: np.ndarray  # (E, H, 2) their velocities over the last step, m/s
    robot_xy: np.ndarray  # (E, 2)
    robot_velocity: np.ndarray  # (E, 2) m/s, world frame, over the last step
    boxes: np.ndarray  # (B, 5) obstacle boxes x0, y0, x1, y1, height of every env, concatenated
    box_start: np.ndarray  # (E + 1,) env e's boxes are boxes[box_start[e]:box_start[e + 1]]
    dt: float  # seconds per step


def generator_from_state(state: dict) -> np.random.Generator:
    """A numpy Generator continuing from ``bit_generator.state`` (plain data)."""
    bits = getattr(np.random, state["bit_generator"])()
    bits.state = state
    return np.random.Generator(bits)


Avoidance = Callable[[np.ndarray, AvoidanceContext], np.ndarray]  # preferred (E, H, 2) -> velocities (E, H, 2)


class Humanoids:
    """Positions and plans of ``n_humans`` humanoids in each of ``num_envs`` envs."""

    def __init__(self, cfg: SimConfig, num_envs: int, avoidance: Avoidance | None = None):
        self.cfg = cfg
        self.avoidance = avoidance
        shape = (num_envs, cfg.n_humans)
        self.pos = np.zeros(shape + (2,))
        self.velocity = np.zeros(shape + (2,))  # over the last step, m/s
        self.waypoints = np.zeros(shape + (MAX_WAYPOINTS, 2))
        self.n_waypoints = np.ones(shape, dtype=np.int64)
        self.next_wp = np.zeros(shape, dtype=np.int64)
        self.pause = np.zeros(shape, dtype=np.int64)
        self.speed_factor = np.ones(shape)
        self.navs: list = [None] * num_envs
        self.rngs: list = [None] * num_envs

    STATE = ("pos", "velocity", "waypoints", "n_waypoints", "next_wp", "pause", "speed_factor")

    def state(self) -> dict:
        """The humanoids' between-step state as arrays and plain data (the navigation
        grids are the worlds', restored with them)."""
        return {"arrays": {k: getattr(self, k).copy() for k in self.STATE},
                "rngs": [None if g is None else g.bit_generator.state for g in self.rngs]}

    def load_state(self, state: dict, navs: list):
        for k in self.STATE:
            setattr(self, k, np.array(state["arrays"][k], dtype=getattr(self, k).dtype))
        self.navs = list(navs)
        self.rngs = [None if s is None else generator_from_state(s) for s in state["rngs"]]

    def reset_env(self, e: int, nav, rng: np.random.Generator, starts: np.ndarray, first_fields: list):
        """Place env ``e``'s humanoids at ``starts`` and plan each one's first walk, using the
        distance field from its start (``first_fields[k]``) to avoid a second search."""
        self.navs[e], self.rngs[e] = nav, rng
        self.pos[e] = starts
        self.velocity[e] = 0.0
        self.pause[e] = 0
        base = 0.5 if self.cfg.speed_mode == "half" else 1.0
        self.speed_factor[e] = base
        for k in range(self.cfg.n_humans):
            goal = self._pick_goal(nav, rng, first_fields[k])
            self._set_path(e, k, nav.path(first_fields[k], goal)[::-1])

    def step(self, dt: float, robot_xy: np.ndarray, robot_velocity: np.ndarray | None = None,
             boxes: np.ndarray | None = None, box_start: np.ndarray | None = None):
        """Advance every humanoid by one step of ``dt`` seconds. The robot's velocity and
        the obstacles matter only to an avoidance model."""
        cfg = self.cfg
        if cfg.speed_mode == "random":
            for e, rng in enumerate(self.rngs):
                change = rng.random(cfg.n_humans) < cfg.random_speed_change_prob
                self.speed_factor[e, change] = rng.uniform(0.2, 1.0, int(change.sum()))
        idx = np.minimum(self.next_wp, self.n_waypoints - 1)[..., None, None]
        target = np.take_along_axis(self.waypoints, np.broadcast_to(idx, idx.shape[:-2] + (1, 2)), axis=-2)[..., 0, :]
        delta = target - self.pos
        dist = np.linalg.norm(delta, axis=-1)
        walking = (self.pause == 0) & (self.next_wp < self.n_waypoints)
        step_len = cfg.human_speed * self.speed_factor * dt
        scale = np.where(dist > step_len, step_len / np.maximum(dist, 1e-12), 1.0)
        preferred = np.where(walking[..., None], delta * scale[..., None] / dt, 0.0)
        if self.avoidance is None:
            velocity = preferred
        else:
            E = len(self.pos)
            robot_velocity = np.zeros((E, 2)) if robot_velocity is None else robot_velocity
            context = AvoidanceContext(self.pos, self.velocity, robot_xy, robot_velocity,
                                       np.zeros((0, 5)) if boxes is None else boxes,
                                       np.zeros(E + 1, dtype=np.int64) if box_start is None else box_start, dt)
            velocity = self.avoidance(preferred, context)
        self.pos = self.pos + velocity * dt
        self.velocity = velocity
        radius = max(cfg.waypoint_radius, ARRIVAL_ROUNDING)
        arrived = walking & (np.linalg.norm(target - self.pos, axis=-1) < radius)
        self.next_wp += arrived
        self.pause = np.maximum(self.pause - 1, 0)
        for e, k in zip(*np.nonzero(arrived & (self.next_wp >= self.n_waypoints))):
            self._arrive(e, k)
        for e, k in zip(*np.nonzero((self.pause == 1) & (self.next_wp >= self.n_waypoints))):
            self._replan(e, k)

    def _arrive(self, e: int, k: int):
        cfg, rng = self.cfg, self.rngs[e]
        if rng.random() < cfg.pause_prob and cfg.pause_max_steps > 0:
            self.pause[e, k] = int(rng.integers(max(cfg.pause_min_steps, 1), cfg.pause_max_steps + 1)) + 1
        else:
            self._replan(e, k)

    def _replan(self, e: int, k: int):
        nav, rng = self.navs[e], self.rngs[e]
        field = nav.distance_field(self.pos[e, k])
        goal = self._pick_goal(nav, rng, field)
        self._set_path(e, k, nav.path(field, goal)[::-1])
        self.pause[e, k] = 0

    @staticmethod
    def _pick_goal(nav, rng, field) -> np.ndarray:
        """A random navigable goal at least MIN_GOAL_DISTANCE away (geodesic), if any."""
        cells = nav.nav_cells
        for _ in range(20):
            ij = cells[int(rng.integers(len(cells)))]
            if MIN_GOAL_DISTANCE <= field[ij[0], ij[1]] < np.inf:
                break
        return nav.cell_center(ij)

    def _set_path(self, e: int, k: int, path: np.ndarray):
        """Walk ``path`` (its first point is where the humanoid stands)."""
        path = path[1:MAX_WAYPOINTS + 1] if len(path) > 1 else path
        self.waypoints[e, k, : len(path)] = path
        self.n_waypoints[e, k] = len(path)
        self.next_wp[e, k] = 0
