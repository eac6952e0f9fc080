"""The social-navigation task on top of the physics and sensing of ``SocialNavSim``:
what counts as found, the reward, termination, the per-step record of each episode and
its metrics at the end. A new measure goes here (and into ``metrics.py``); the
simulator only says where everything is and what the cameras saw.
"""

from __future__ import annotations

import numpy as np

from sda.sim import metrics as M
from sda.sim.config import SimConfig
from sda.sim.failures import FAILURE_CAUSES, failure_cause
from sda.sim.geometry import in_band
from sda.sim.reward import social_nav_reward
from sda.sim.world import DT


class SocialNavTask:
    """Per-env episode bookkeeping of a batch of ``num_envs`` envs."""

    def __init__(self, cfg: SimConfig, num_envs: int):
        self.cfg = cfg
        E, T = num_envs, cfg.max_steps
        self.prev_distance = np.zeros(E)
        self.seen = np.zeros(E, dtype=bool)
        self.done = np.ones(E, dtype=bool)
        self.reward = np.zeros(E, dtype=np.float32)
        self.terminated = np.zeros(E, dtype=bool)
        self.truncated = np.zeros(E, dtype=bool)
        self.collided = np.zeros(E, dtype=bool)
        self.found_steps = np.zeros(E, dtype=np.int64)  # for the success term (Habitat's nav_seek_success)
        # training ends an episode on its success step where the reward says so; the
        # evaluation loop turns it off (Habitat evaluates with end_on_success=False)
        self.end_on_success = cfg.reward.end_on_success
        self.hist_found = np.zeros((E, T), dtype=bool)
        self.hist_distance = np.zeros((E, T), dtype=np.float32)
        self.hist_speed = np.zeros((E, T), dtype=np.float32)
        self.hist_human = np.zeros((E, T, 2), dtype=np.float32)
        self.hist_visible = np.zeros((E, T), dtype=bool)  # for the failure causes (failures.py)
        self.hist_bearing = np.zeros((E, T), dtype=np.float32)
        self.hist_clearance = np.zeros((E, T), dtype=np.float32)
        self.episode_metrics: list = [None] * E

    STATE = ("prev_distance", "seen", "done", "reward", "terminated", "truncated", "collided", "found_steps",
             "hist_found", "hist_distance", "hist_speed", "hist_human", "hist_visible", "hist_bearing",
             "hist_clearance")

    def state(self) -> dict:
        """The task's between-step state as arrays and plain data."""
        return {"arrays": {k: getattr(self, k).copy() for k in self.STATE},
                "episode_metrics": [None if m is None else dict(m) for m in self.episode_metrics],
                "end_on_success": bool(self.end_on_success)}

    def load_state(self, state: dict):
        for k in self.STATE:
            setattr(self, k, np.array(state["arrays"][k], dtype=getattr(self, k).dtype))
        self.episode_metrics = [None if m is None else dict(m) for m in state["episode_metrics"]]
        self.end_on_success = bool(state["end_on_success"])

    def start(self, e: int):
        """A new episode begins in env ``e``."""
        self.seen[e] = False
        self.done[e] = False
        self.found_steps[e] = 0
        self.episode_metrics[e] = None

    def update(self, stepped: np.ndarray, steps: np.ndarray, distance: np.ndarray, band_distance: np.ndarray,
               reward_distance: np.ndarray, bearing: np.ndarray, visible: np.ndarray, collided: np.ndarray,
               forward_speed: np.ndarray, target_xy: np.ndarray, clearance: np.ndarray) -> np.ndarray:
        """Score the current state of every env (``stepped``: the envs that just took a
        step, the others were only reset). ``distance`` is Euclidean (TD, FD);
        ``band_distance`` is what the follow band of "found" is judged by and
        ``reward_distance`` what the reward measures; ``clearance`` is the robot's distance
        to the nearest obstacle (m). Returns each env's behaviour label; the envs whose
        episode just ended are in ``ended()``."""
        cfg = self.cfg
        band = in_band(band_distance, cfg)
        cos_facing = np.cos(bearing)
        found = band & (cos_facing > cfg.facing_cos)
        collided = collided & stepped
        self.seen |= visible
        self.found_steps += found & stepped
        succeeded = stepped & (self.found_steps >= cfg.success_follow_steps)
        reward = social_nav_reward(cfg, reward_distance, self.prev_distance, cos_facing, forward_speed, collided,
                                   succeeded)
        self.reward = reward * stepped
        self.prev_distance = reward_distance
        self.collided = collided
        self.terminated = collided | (succeeded & self.end_on_success)
        self.truncated = stepped & ~self.terminated & (steps >= cfg.max_steps)
        self._record(stepped, steps, found, distance, forward_speed, target_xy, visible, bearing, clearance)
        return M.behaviour_labels(visible, self.seen, band)

    def _record(self, stepped, steps, found, distance, forward_speed, target_xy, visible, bearing, clearance):
        envs = np.nonzero(stepped)[0]
        if not len(envs):
            return
        t = steps[envs] - 1
        self.hist_found[envs, t] = found[envs]
        self.hist_distance[envs, t] = distance[envs]
        self.hist_speed[envs, t] = forward_speed[envs]
        self.hist_human[envs, t] = target_xy[envs]
        self.hist_visible[envs, t] = visible[envs]
        self.hist_bearing[envs, t] = bearing[envs]
        self.hist_clearance[envs, t] = clearance[envs]

    def ended(self) -> np.ndarray:
        """Envs whose episode ended on the last update and has not been finished yet."""
        return np.nonzero((self.terminated | self.truncated) & ~self.done)[0]

    def finish(self, e: int, steps: int, nav, robot_start: np.ndarray, **ids) -> dict:
        """Close env ``e``'s episode of ``steps`` steps: its metrics (plus ``ids``, such as
        the episode id and scene index) from the record, the map ``nav`` and the start."""
        cfg = self.cfg
        field = nav.distance_field(robot_start)
        cells = np.clip((self.hist_human[e, :steps] / nav.res).astype(np.int64), 0, np.array(nav.nav.shape) - 1)
        geo = field[cells[:, 0], cells[:, 1]]
        oracle = M.oracle_steps(geo, cfg.max_lin_vel * DT, cfg.follow_max, cfg.max_steps)
        out = M.episode_metrics(self.hist_found[e, :steps], self.hist_distance[e, :steps],
                                self.hist_speed[e, :steps], bool(self.collided[e]), oracle, cfg)
        cause = failure_cause(out, self.hist_speed[e, :steps], self.hist_visible[e, :steps],
                              self.hist_bearing[e, :steps], self.hist_clearance[e, :steps])
        out["failure_cause"] = float(FAILURE_CAUSES.index(cause))
        out.update({k: float(v) for k, v in ids.items()})
        self.done[e] = True
        self.episode_metrics[e] = out
        return out
